# core: pure computation, no gRPC, no RocksDB, files only through streams.
# One module per folder, listed bottom up in the order data flows through
# them; each may include only the modules in its DEPS and theirs
# (cmake/diamesh_module.cmake checks it at build time).

# Speed plumbing (sorting, deduplication, numbering, huge pages) and the
# byte coding of every binary format.
diamesh_module(diamesh_util FILES
  util/huge_page_vector.h util/radix_sort.h util/recent_keys.h util/key_numbering.h
  util/sort_prefix.h util/coding.h util/coding.cc util/machine_memory.h util/machine_memory.cc
  LIBS ZLIB::ZLIB absl::strings)

# The grid: points, cubes, Morton codes, and the two mesh types.
diamesh_module(diamesh_grid FILES
  grid/hypercube.h grid/hypercube.cc grid/grid_bits.h grid/cube_mesh.h grid/cube_mesh.cc
  grid/simplex_mesh.h grid/point_mesh.h grid/exact_det.h
  DEPS diamesh_util
  LIBS absl::status absl::statusor absl::strings)

# Text and VTK file formats of the two mesh types, through streams.
diamesh_module(diamesh_io FILES
  io/line_reader.h io/line_reader.cc io/chunk_writer.h io/cubes_format.h io/cubes_format.cc
  io/simplices_format.h io/simplices_format.cc io/vtu_writer.h io/vtu_writer.cc
  DEPS diamesh_grid
  LIBS absl::flat_hash_map PkgConfig::LIBDEFLATE Threads::Threads)

# Nested hypercubic meshes: balancing, the cube tree, Algorithm 1's vertex
# cache, generators and size estimates.
diamesh_module(diamesh_cubes FILES
  cubes/balance.h cubes/balance.cc cubes/cube_tree.h cubes/cube_tree.cc
  cubes/vertex_cache.h cubes/vertex_cache.cc cubes/cube_mesh_generators.h
  cubes/cube_mesh_generators.cc cubes/size_estimate.h cubes/size_estimate.cc
  DEPS diamesh_grid
  LIBS absl::btree absl::flat_hash_map absl::flat_hash_set)

# Bisection: diamonds, the cube template, Algorithms 2-3 and what they refine.
diamesh_module(diamesh_bisection FILES
  bisection/diamond.h bisection/diamond.cc bisection/cube_template.h
  bisection/cube_template.cc bisection/triangulate.h bisection/triangulate.cc
  bisection/refined_diamonds.h bisection/refined_diamonds.cc
  bisection/diamond_levels.h bisection/diamond_levels.cc
  DEPS diamesh_cubes
  LIBS absl::flat_hash_map absl::flat_hash_set)

# The diamond encoding, its file form and incremental cube parts.
diamesh_module(diamesh_encoding FILES
  encoding/mask.h encoding/diamond_encoding.h encoding/diamond_encoding.cc encoding/cube_parts.h
  encoding/cube_parts.cc encoding/diamond_file.h encoding/diamond_file.cc
  DEPS diamesh_bisection
  LIBS absl::flat_hash_set)

# Sigma_d: the diamond hierarchy.
diamesh_module(diamesh_hierarchy FILES
  hierarchy/diamond_hierarchy.h hierarchy/diamond_hierarchy.cc
  DEPS diamesh_encoding)

# Scalar fields (Section 6): volumes, synthetic fields, sampling, interpolation.
diamesh_module(diamesh_field FILES
  field/scalar_field.h field/scalar_field.cc field/volume_reader.h field/volume_reader.cc
  field/synthetic_fields.h field/synthetic_fields.cc field/grid_sampling.h
  field/grid_sampling.cc field/field_interpolation.h field/field_interpolation.cc
  DEPS diamesh_io
  LIBS absl::flat_hash_map ZLIB::ZLIB)

# Adaptation to a field: interpolation error, refinement by error, the
# search for epsilon.
diamesh_module(diamesh_adapt FILES
  adapt/interpolation_error.h adapt/interpolation_error.cc adapt/error_refinement.h
  adapt/error_refinement.cc adapt/epsilon_search.h adapt/epsilon_search.cc
  DEPS diamesh_hierarchy diamesh_field
  LIBS absl::str_format)

# The Plantinga-Vegter baseline Sigma_p.
diamesh_module(diamesh_baseline FILES
  baseline/plantinga_vegter.h baseline/plantinga_vegter.cc
  DEPS diamesh_cubes)

# Isosurfaces by marching simplices, and exact axis-aligned slices.
diamesh_module(diamesh_surface FILES
  surface/isosurface.h surface/isosurface.cc surface/axis_slice.h surface/axis_slice.cc
  DEPS diamesh_cubes diamesh_field
  LIBS absl::flat_hash_map)

# Validators: conformity, orientation, volume, Theorem 5.1, deltas.
diamesh_module(diamesh_validate FILES
  validate/validate.h validate/validate.cc validate/delta_check.h validate/delta_check.cc
  DEPS diamesh_bisection
  LIBS absl::flat_hash_map absl::flat_hash_set absl::hash)

# All of core, for the layers above that use most of it.
diamesh_module(diamesh_core DEPS
  diamesh_util diamesh_grid diamesh_io diamesh_cubes diamesh_bisection diamesh_encoding
  diamesh_hierarchy diamesh_field diamesh_adapt diamesh_baseline diamesh_surface
  diamesh_validate)
