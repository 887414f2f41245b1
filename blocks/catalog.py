"""Imports every block module so each registers its type (see ``core.registry``)."""
