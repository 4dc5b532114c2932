"""The per-sample numerics of the extended Jacobian behind one Backend protocol (backend.py):
batched numpy for every chain (numpy_backend.py), numba loops for planar chains (kernel.py) and URDF arms' position and pose tasks (spatial_kernel.py), bound by compiled.py."""
