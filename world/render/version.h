// Which look the cameras render. Datasets record it (the episode attribute and
// the manifest's settings `renderer_version`) and training runs carry their
// data's, so that images of two looks are not mixed, nor a model scored on a
// look it never saw, without a word.
//   1: the sun's shadows from a shadow map, on every surface (to 2026-12-24).
//   2: the sun's shadows as geometry on the flat surfaces (roads, sidewalks,
//      ground); actors lit as the ground under them; walls and roofs by their
//      orientation alone.
#pragma once

namespace dt {

constexpr int kRendererVersion = 2;

}  // namespace dt
