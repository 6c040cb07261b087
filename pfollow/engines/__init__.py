"""Engines: how a configured run is computed.

``pinocchio`` steps in Python with Pinocchio's numerical algorithms (the reference);
``compiled`` runs the whole closed loop as one CasADi function, generated as C where a
compiler is found. :mod:`.arm` is the symbolic rigid-body model the compiled engine uses.
"""
