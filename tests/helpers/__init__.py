"""Helpers shared by the test files: random chains (``chains``) and quantities the tests derive from
armlab's outputs themselves (``dynamics``)."""
