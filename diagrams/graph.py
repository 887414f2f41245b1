"""The direct-feedthrough graph of a diagram: output-call order, algebraic loops."""

from __future__ import annotations

from typing import Mapping


from slipsim.blocks.core import Block

from slipsim.diagrams.schema import Connection, DiagramError


def _order_calls(blocks: Mapping[str, Block], drivers: Mapping[tuple[str, str], Connection], file: str) -> list[str]:
    """Block names in output-call order (see :func:`_order_groups`)."""
    return [n for n, _ in _order_groups(blocks, drivers, file)]


def _order_groups(
    blocks: Mapping[str, Block], drivers: Mapping[tuple[str, str], Connection], file: str
) -> list[tuple[str, tuple[int, ...]]]:
    """Block output calls in a topological order of the feedthrough graph.

    Nodes are (block, output); ``(a, y) -> (b, o)`` when ``a.y`` drives an input
    of ``b`` that ``b.o`` reads at the same instant (the kernels' per-output
    feedthrough). A cycle is an algebraic loop: :class:`DiagramError` names the
    blocks on it. The result lists block names; a block appears twice only when
    some of its outputs must precede another block and others follow it (each
    call recomputes all of a block's outputs, and later calls see complete
    inputs).
    """
    nodes: list[tuple[str, int]] = []
    for n, b in blocks.items():
        nodes.extend((n, j) for j in range(b.noutputs))
    succ: dict[tuple[str, int], list[tuple[tuple[str, int], Connection]]] = {v: [] for v in nodes}
    indeg = {v: 0 for v in nodes}
    for (dst, dsig), c in drivers.items():
        db = blocks[dst]
        ui = db.input_labels.index(dsig)
        si = blocks[c.src].output_labels.index(c.src_signal)
        for j, ft in enumerate(db.kernel.feedthrough):
            if ui in ft:
                succ[(c.src, si)].append(((dst, j), c))
                indeg[(dst, j)] += 1
    # Kahn's algorithm. To call each block as few times as possible, prefer the
    # block just emitted, then nodes whose block has every remaining output
    # ready (a block is split only when the graph forces it).
    ready = [v for v in nodes if indeg[v] == 0]
    order: list[tuple[str, int]] = []
    left = {n: blocks[n].noutputs for n in blocks}
    last = None
    while ready:
        pick = next((i for i, v in enumerate(ready) if v[0] == last), None)
        if pick is None:
            nready: dict[str, int] = {}
            for v in ready:
                nready[v[0]] = nready.get(v[0], 0) + 1
            pick = next((i for i, v in enumerate(ready) if nready[v[0]] == left[v[0]]), 0)
        v = ready.pop(pick)
        left[v[0]] -= 1
        order.append(v)
        last = v[0]
        for w, _ in succ[v]:
            indeg[w] -= 1
            if indeg[w] == 0:
                ready.append(w)
    if len(order) < len(nodes):
        _raise_loop(succ, {v for v in nodes if indeg[v] > 0}, file)
    return _compress(order)


def _raise_loop(succ, remaining, file: str) -> None:
    # Every node Kahn could not emit has a predecessor it could not emit either,
    # so walking backwards from any of them must close a cycle.
    pred: dict = {}
    for v, outs in succ.items():
        for w, c in outs:
            if v in remaining and w in remaining:
                pred.setdefault(w, []).append((v, c))
    v = min(remaining)
    conns: list[Connection] = []
    seen: dict[tuple[str, int], int] = {}
    while v not in seen:
        seen[v] = len(conns)
        u, c = pred[v][0]
        conns.append(c)
        v = u
    conns = conns[seen[v]:][::-1]  # forward direction along the loop
    cyc_conns = conns
    blocks_on: list[str] = []
    for c in cyc_conns:
        if c.src not in blocks_on:
            blocks_on.append(c.src)
    chain = " -> ".join(blocks_on + [blocks_on[0]])
    first = min(cyc_conns, key=lambda c: c.line or 0)
    raise DiagramError(
        file, first.line, str(first),
        f"algebraic loop through blocks {chain} (each passes an input straight to an output at the same "
        f"instant; break the loop with a block that has state or a sample delay)",
    )


def _compress(order: list[tuple[str, int]]) -> list[tuple[str, tuple[int, ...]]]:
    """Block call sequence (block, outputs) from an ordered list of (block, output) nodes."""
    calls: list[tuple[str, list[int]]] = []
    for n, j in order:
        if calls and calls[-1][0] == n:
            calls[-1][1].append(j)
        else:
            calls.append((n, [j]))
    return [(n, tuple(js)) for n, js in calls]

