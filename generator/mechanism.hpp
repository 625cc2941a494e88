#pragma once
// Pictures of the mechanism: the positions of the model's [[body]] masses and [[point]]s along a
// trajectory, as a strip of SVG snapshots (Markdown worksheets) and as the frames of the HTML
// worksheet's animation.
//   - with [[point]]s: a segment from each point's `from` (the previous point, the pivot) to it,
//     the bodies as discs; without: a chain from the pivot (the origin) through the bodies;
//   - positions in the plane of their first and last (up) component; three-component positions
//     in an oblique view (x + y/2, z + 3y/10), so motion along y shows.

#include <string>
#include <vector>

#include "figures.hpp"
#include "model.hpp"

namespace elgen {

struct mechanism_shape {
  std::vector<std::pair<int, int>> segments;  // point indices (-1: the pivot)
  std::vector<int> discs;                     // the bodies' point indices
  std::vector<std::string> names;             // of every point, in order (bodies first)
};

// What the model draws; nothing (no segments, no discs) when it has no bodies and no points.
mechanism_shape shape_of(const model& m);

// The drawn points' positions in the picture's plane at one state.
struct mechanism_frame {
  double t = 0;
  std::vector<double> x, z;
};

// The frames at every row of the trajectory (columns as elsim writes them), with the parameter
// values given (the model's defaults where missing). A row the positions cannot be evaluated at
// (a value not finite) is left out.
std::vector<mechanism_frame> mechanism_frames(const model& m,
                                              const std::vector<std::pair<std::string, double>>& parameters,
                                              const csv_table& trajectory);

// An SVG strip of `count` snapshots: the first frame, the frames at the first events (marked with
// the event's name) and evenly spaced ones, all in one scale.
std::string mechanism_strip_svg(const model& m, const std::vector<mechanism_frame>& frames, const csv_table& events,
                                std::size_t count = 6);

// The frames as JSON for the HTML animation: {"segments", "discs", "t": [...], "x": [[...], ...],
// "z": [[...], ...], "events": [[t, name], ...]}.
std::string mechanism_json(const mechanism_shape& shape, const std::vector<mechanism_frame>& frames,
                           const csv_table& events);

}  // namespace elgen
