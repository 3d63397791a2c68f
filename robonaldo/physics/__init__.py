"""Physics backends behind one interface (issue 2, item 5)."""

from robonaldo.physics.backend import BackendUnavailable, PhysicsBackend, check_device, may_be_set, make_backend

__all__ = ["BackendUnavailable", "PhysicsBackend", "check_device", "make_backend", "may_be_set"]
