#pragma once
// render/: turning slices into pictures and point files. The stage's public header.
#include "render/camera_path.h"
#include "render/image.h"
#include "render/image_metrics.h"
#include "render/output_file.h"
#include "render/pick.h"
#include "render/point_export.h"
#include "render/point_warp.h"
#include "render/splat.h"
