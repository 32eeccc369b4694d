"""What the solvers are checked against: literature tables with their citations.

Installed as the package data ``sphverify.references``; read a table with
``importlib.resources.files("sphverify.references") / NAME``.
"""
