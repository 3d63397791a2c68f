"""Physics backends behind one interface (issue 2, item 5)."""

from robonaldo.physics.backend import PhysicsBackend, make_backend

__all__ = ["PhysicsBackend", "make_backend"]
