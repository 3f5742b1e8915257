"""Terrain: STL import with checks, DEM and point clouds to STL, particle models of coasts.

Modules, one job each:
- stl: read and check STL files (binary/ASCII), `inspect_stl` for uploads
- raster: triangles rasterised onto vertical lattice columns (heights, solid parity)
- heightfield: terrain height z(x, y) on a grid, for particles and inundation maps
- lattice: the particle lattice of a scene's domain
- model: `build_terrain_model(scene)` -> fluid and wall particles
- grid, delaunay: points / DEM rasters -> structured grid -> Delaunay surface -> STL
- demo, monai: the built-in example terrains
- commands: `runup terrain ...` command-line entry points
"""
