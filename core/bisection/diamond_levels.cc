#include "core/bisection/diamond_levels.h"

#include <cstdint>
#include <optional>

#include "core/bisection/diamond.h"

namespace diamesh {

void FillDiamondLevels(SimplexMesh& mesh) {
  const int d = mesh.dim;
  mesh.level.resize(mesh.num_simplices());
  for (size_t t = 0; t < mesh.num_simplices(); ++t) {
    const uint32_t* s = mesh.simplex(t);
    const int end = d - mesh.diamond_class[t];
    Point mid{};
    for (int k = 0; k < d; ++k) {
      mid[k] = (mesh.coords[size_t{s[0]} * d + k] + mesh.coords[size_t{s[end]} * d + k]) / 2;
    }
    const std::optional<Diamond> dm = Diamond::FromCentre(d, mesh.grid, mid);
    mesh.level[t] = dm ? static_cast<uint8_t>(dm->cube_level()) : 0;
  }
}

}  // namespace diamesh
