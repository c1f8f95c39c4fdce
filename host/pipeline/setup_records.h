// setup_records.h: what host code reading TriSetup records back needs. setup_triangle_groups
// writes no record for a triangle it culls (its readers see the empty tri_bounds entry), so the
// slot may hold an earlier frame's values until enqueue_culled_record_completion writes it; the
// host then gives every culled record culled_tri_setup's fields (setup_triangles.cl).
#pragma once

#include <vector>

#include "clraster_types.h"

namespace clr {

// Zero edges, an empty box and depth 1 in every culled triangle record (line and point slots,
// written whole by setup_lines, are left as they are).
void canonicalize_culled_records(std::vector<TriSetup>& records);

}  // namespace clr
