// The operator registry: every operator a job can name, with its options declared once
// (type, default, help). `hv ops` prints it and docs/format/job.md is generated from it.
#include "jobs/job.h"

namespace hv {

std::string option_type_name(OptionType t) {
  switch (t) {
    case OptionType::kBool: return "bool";
    case OptionType::kInt: return "int";
    case OptionType::kDouble: return "number";
    case OptionType::kString: return "string";
    case OptionType::kVector: return "array";
    case OptionType::kKeyframes: return "keyframes";
  }
  return "?";
}

const std::vector<OperatorSpec>& operator_registry() {
  using T = OptionType;
  static const std::vector<OperatorSpec> ops = {
      {"ops.slice",
       "Set the current hyperslice (paper Sect. 3.1, Eq. 3). Later render and export steps use it.",
       {
           {"kind", T::kString, "time", "time: one slice per output frame; hyperplane: n.p = d; line: the "
                                         "oblique slice of a line drawn in a camera's view (Sect. 3.2)"},
           {"in", T::kInt, "0", "time: first frame of the slice, relative to the output frame (in point)"},
           {"out", T::kInt, "0", "time: last frame of the slice, relative to the output frame (out point)"},
           {"normal", T::kVector, "[0, 0, 0, 1]", "hyperplane: 4D normal n over (x, y, z, s t)", false, 4},
           {"offset", T::kDouble, "0", "hyperplane: offset d"},
           {"thickness", T::kDouble, "0.02", "hyperplane/line: half-thickness dd of the slab, scene units"},
           {"time_scale", T::kDouble, "1", "hyperplane/line: s, scene units per second of time"},
           {"camera", T::kString, "", "line: capture camera whose view the line is drawn in"},
           {"from", T::kVector, "[0, 0]", "line: first screen point (column, row)", false, 2},
           {"to", T::kVector, "[0, 0]", "line: second screen point (column, row)", false, 2},
       }},
      {"ops.select",
       "Set or combine a named selection with a basic tool (Sect. 4.1): marquee or lasso in a camera's view "
       "(extruded through the scene, hidden surfaces included), the 3D paintbrush (sphere centres from the "
       "rendered z-buffer) or explicit spheres. Changes the store; selection steps run first, in order.",
       {
           {"name", T::kString, "", "the selection to create or change", true},
           {"mode", T::kString, "replace", "replace, add, difference or intersection"},
           {"tool", T::kString, "marquee", "marquee, lasso, brush or spheres"},
           {"camera", T::kString, "", "marquee/lasso/brush: the capture camera the region is drawn in"},
           {"frames", T::kVector, "[-1, -1]", "marquee/lasso: first and last frame (-1: the job's)", false, 2},
           {"rect", T::kVector, "[0, 0, 0, 0]", "marquee: x0, y0, x1, y1 in pixels", false, 4},
           {"polygon", T::kVector, "[]", "lasso: x0, y0, x1, y1, ... (at least 3 points)"},
           {"stroke", T::kVector, "[]", "brush: screen points x0, y0, x1, y1, ..."},
           {"frame", T::kInt, "-1", "brush: the frame the stroke is painted on (-1: the job's first)"},
           {"radius", T::kDouble, "0.05", "brush/spheres: sphere radius, metres"},
           {"depth", T::kString, "nearest", "brush: sphere depth from the z-buffer: nearest or median over the footprint"},
           {"spheres", T::kVector, "[]", "spheres: x, y, z, frame, ... (scene units)"},
       }},
      {"ops.select.graphcut",
       "4D graph-cut object selection (Sect. 4.2-4.4): object (red) and background (blue) strokes, as sphere "
       "centres or as screen points painted in a capture camera, and a region of interest (green) as a box or a "
       "marquee over a frame range; the labels go to a named selection. A ROI too big for --mem is cut in "
       "overlapping temporal windows.",
       {
           {"name", T::kString, "", "the selection to write", true},
           {"mode", T::kString, "replace", "replace, add, difference or intersection"},
           {"roi", T::kVector, "[]", "region of interest as a box: x0, y0, z0, x1, y1, z1 (scene units)"},
           {"roi_rect", T::kVector, "[]", "region of interest as a marquee in camera: x0, y0, x1, y1 in pixels, "
                                          "extruded through the scene"},
           {"frames", T::kVector, "[-1, -1]", "first and last frame of the region of interest (-1: the job's)", false, 2},
           {"camera", T::kString, "", "the capture camera of roi_rect, object_stroke and background_stroke"},
           {"object", T::kVector, "[]", "object strokes as sphere centres: x, y, z, frame, ... (scene units)"},
           {"background", T::kVector, "[]", "background strokes as sphere centres: x, y, z, frame, ..."},
           {"object_stroke", T::kVector, "[]", "object strokes painted in camera: x, y, frame, ... (pixels); each "
                                               "point's sphere sits on the surface under it"},
           {"background_stroke", T::kVector, "[]", "background strokes painted in camera: x, y, frame, ... (pixels)"},
           {"depth", T::kString, "nearest", "screen strokes: sphere depth from the z-buffer: nearest or median"},
           {"radius", T::kDouble, "0.05", "stroke sphere radius, metres"},
           {"r_intra", T::kDouble, "0.02", "intra-frame arc radius r_I, metres"},
           {"r_inter", T::kDouble, "0.04", "inter-frame arc radius r_T, metres"},
           {"k", T::kInt, "8", "nearest neighbours per node (k/2 across frames)"},
           {"max_colour_diff", T::kDouble, "0.1", "no arc between samples whose colours differ more (mean |dRGB|, 0-1)"},
           {"max_normal_diff", T::kDouble, "0.1", "no arc between samples whose normals differ more ((1 - n.n')/2)"},
           {"eta_c", T::kDouble, "0.08", "Eq. 6 colour deviation"},
           {"eta_n", T::kDouble, "0.12", "Eq. 6 normal deviation"},
           {"lambda_intra", T::kDouble, "1", "weight of intra-frame arcs (lambda_I, Eq. 4)"},
           {"lambda_inter", T::kDouble, "1", "weight of inter-frame arcs (lambda_T, Eq. 4)"},
           {"components", T::kInt, "5", "Gaussians per colour model (K)"},
           {"window_overlap", T::kInt, "2", "out of core: frames each temporal window re-solves past its seam"},
       }},
      {"render.splat",
       "Render the current slice with EWA splatting and boundary matting (Sect. 6) to EXR/PNG frames.",
       {
           {"output", T::kString, "", "output path without extension; {frame} / {frame:04} expand", true},
           {"camera", T::kString, "cam0", "a capture camera's name, 'orbit', 'path' (keyframes), 'matrix' "
                                           "(K and world_to_camera below) or 'auto' (frames the slice's bounds)"},
           {"K", T::kVector, "[500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]", "matrix: intrinsics, row-major 3x3, pixels", false, 9},
           {"world_to_camera", T::kVector, "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]",
            "matrix: pose [R|t], row-major 3x4 (x right, y down, z forward)", false, 12},
           {"width", T::kInt, "0", "image width (0: the capture camera's, else 640)"},
           {"height", T::kInt, "0", "image height (0: the capture camera's, else 480)"},
           {"fov", T::kDouble, "60", "horizontal field of view of virtual cameras, degrees"},
           {"orbit_centre", T::kVector, "[0, 1, -1]", "orbit: point looked at", false, 3},
           {"orbit_radius", T::kDouble, "3.5", "orbit: distance from the centre"},
           {"orbit_height", T::kDouble, "0.8", "orbit: height above the centre"},
           {"orbit_degrees", T::kVector, "[-60, 60]", "orbit: start and end angle (0 = +z)", false, 2},
           {"keyframes", T::kKeyframes, "[]", "path: [{frame, position = [x,y,z], look_at = [x,y,z]}, ...]"},
           {"exr", T::kBool, "true", "write OUTPUT.exr (R, G, B, A, Z, id)"},
           {"png", T::kBool, "true", "write OUTPUT.png (8-bit sRGB + alpha)"},
           {"video", T::kBool, "false", "after the last frame, encode the PNGs to an MP4 with ffmpeg, if installed"},
           {"splat_scale", T::kDouble, "0.35", "Gaussian std-dev per unit of a sample's tangents"},
           {"lowpass", T::kDouble, "0.1", "EWA low-pass filter variance, px^2"},
           {"depth_tolerance", T::kDouble, "0.03", "relative depth window of the visible surface"},
           {"boundary_alpha", T::kDouble, "0.75", "alpha of silhouette samples (boundary matting; 1 = off)"},
           {"view_dependent", T::kBool, "true", "time slices with job.capture: weight colours by capture camera "
                                                 "angle (view-dependent texturing)"},
           {"view_sigma", T::kDouble, "10", "view-dependent texturing falloff, degrees"},
           {"selection", T::kString, "", "render only the samples of this named selection (a cutout)"},
       }},
      {"export.points",
       "Write the current slice as a point cloud: PLY (Blender, CloudCompare), Draco or OpenVDB points (Houdini).",
       {
           {"output", T::kString, "", "output path with extension; {frame} / {frame:04} expand", true},
           {"format", T::kString, "ply", "ply, drc or vdb"},
           {"draco_bits", T::kInt, "16", "drc: position quantisation bits"},
           {"selection", T::kString, "", "export only the samples of this named selection"},
       }},
  };
  return ops;
}

const OperatorSpec* find_operator(const std::string& name) {
  for (const OperatorSpec& o : operator_registry()) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

}  // namespace hv
