#pragma once
// ops/: operators over the video hypervolume. The stage's public header.
// Slicing (Sect. 3) now; selection (Sect. 4) and editing (Sect. 5) to come.
#include "ops/slice.h"
#include "ops/slice_reader.h"
