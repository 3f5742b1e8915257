"""Products made from a run's result.h5: XDMF for ParaView, PNG images, inundation grids, scores.

Each module has one job and can be used alone:

- `engine.output.xdmf.write_xdmf(h5_path, xdmf_path)`
- `engine.output.images.render_images(h5_path, out_dir, size=(1280, 720))`
- `engine.output.inundation.InundationGrid` (accumulated in the time loop)
- `engine.output.scores` (hit rate, false-alarm ratio, CSI; Aida's K and kappa)

Nothing here imports Numba or the solver, so the service can use it cheaply.
"""
