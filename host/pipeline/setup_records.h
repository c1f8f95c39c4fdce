// setup_records.h: what host code reading TriSetup records back needs. setup_triangle_groups
// writes no record for a triangle it culls (its readers see the empty tri_bounds entry), so the
// slot may hold an earlier frame's values until enqueue_culled_record_completion writes it; records
// read back are completed as clraster_types.h defines a culled record.
#pragma once

#include <vector>

#include "clraster_types.h"

namespace clr {

// complete_culled_tri_setup (clraster_types.h) on every culled triangle record (line and point
// slots, written whole by setup_lines, are left as they are).
void canonicalize_culled_records(std::vector<TriSetup>& records);

}  // namespace clr
