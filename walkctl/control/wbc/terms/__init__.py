"""The whole-body QP's tasks and constraints, one module each (``base.py``: what a term is)."""
