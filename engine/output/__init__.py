"""Products made from a run: XDMF for ParaView, PNG images, inundation grids, scores.

Each module has one job and can be used alone:

- `engine.output.hdf5`: the result.h5 writer (the engine's)
- `engine.output.xdmf.write_xdmf(h5_path, xdmf_path)`: ParaView/VTK index of the frames
- `engine.output.images.render_images(h5_path, out_dir, size=(1280, 720))`: PNGs off-screen
- `engine.output.inundation.InundationGrid`: max depth/speed/flux, arrival times, accumulated
  in the time loop; GeoTIFF and GeoJSON export
- `engine.output.scores`: hit rate, false-alarm ratio, CSI; Aida's K and kappa
- `engine.output.products.finish_outputs(...)`: all of the above after the run, in one call

Nothing here imports Numba or the solver, so the service can use it cheaply.
"""
