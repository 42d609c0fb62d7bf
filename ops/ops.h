#pragma once
// ops/: operators over the video hypervolume. The stage's public header.
// Slicing (Sect. 3), the basic selection tools (Sect. 4.1), graph-cut object
// selection (Sect. 4.2-4.4) and editing (Sect. 5: delete, transform, clone, paste).
#include "ops/edit.h"
#include "ops/graphcut.h"
#include "ops/select.h"
#include "ops/slice.h"
#include "ops/slice_reader.h"
