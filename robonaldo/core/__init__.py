"""The ground floor: the typed config schema, strict JSON, rotations, per-world random streams, TeX escaping, thread
counts and the chain vocabulary. Imports nothing else of the package.
"""
