"""The per-sample numerics of the extended Jacobian behind one Backend protocol (backend.py):
batched numpy for every chain (numpy_backend.py), numba loops for planar chains (compiled.py, kernel.py)."""
