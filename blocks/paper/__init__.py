"""The paper's model as blocks: the contact mechanics (limit surface, centre of
rotation, friction limits) and every element of Figure 6 that uses them."""
