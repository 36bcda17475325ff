// One frame of the episode format (docs/datasets.md), field by field: the one
// place that turns what a tick produced (camera images, the BEV frame, the
// ego's state, the other actors, the lights) into the named arrays that
// `collect` writes to HDF5 and that the Python environment hands out as
// numpy arrays. Names, shapes and dtypes are the file's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "world/bev.h"
#include "world/episode_file.h"
#include "world/world.h"

namespace dt {

struct CameraImage;
struct Rig;

// Where the fields go: an episode file (one more frame of each dataset) or an
// in-memory observation.
class FieldSink {
 public:
  virtual ~FieldSink() = default;
  // `data` holds product(shape) elements of `type`, row-major.
  virtual void put(const std::string& name, Dtype type, const std::vector<size_t>& shape,
                   const void* data) = 0;
};

// Each camera's intrinsics (3x3) and extrinsics (camera to ego, 4x4), f64:
// cameras/NAME/intrinsics|extrinsics.
void putCameraConstants(const Rig& rig, FieldSink& out);
// cameras/NAME/rgb (u8 HxWx3), depth_mm (u16 HxW, depth in mm, clamped to
// 0..65535), semantic (u8 HxW), instance (u32 HxW): the outputs each camera has.
void putCameras(const std::vector<CameraImage>& images, FieldSink& out);
// bev/label (u8, 8 bit-packed classes), bev/centre (f32), bev/offset and
// bev/flow (f32 x 2), kBevSize square.
void putBev(const BevFrame& f, FieldSink& out);
// route_map (u8, kRouteSize square).
void putRouteMap(const std::vector<uint8_t>& route, FieldSink& out);
// ego/pose (f64 x, y, z, yaw, pitch, roll), ego/velocity (f32 x 3), ego/speed (f32).
void putEgo(const ActorState& ego, FieldSink& out);
// The [acceleration, steering] action (f32 x 2) and [throttle, brake, steer] (f32 x 3) of a
// control.
void putAction(const std::string& name, const VehicleControl& c, FieldSink& out);
void putControl(const std::string& name, const VehicleControl& c, FieldSink& out);

// One row per actor other than `ego_id`: id, kind, x, y, z, yaw, half length,
// half width, half height, vx, vy (f32), as actors/rows stores them.
constexpr size_t kActorRow = 11;
std::vector<float> actorRows(const Snapshot& snap, int ego_id);
// Each light head's state (u8, LightState), in Town::lights order.
std::vector<uint8_t> lightStates(const Snapshot& snap);

// One field of an observation before it is made: its name, dtype and shape.
// `rows_vary`: the first dimension is a count that changes between episodes
// (actors: parked cars come with the route).
struct FieldSpec {
  std::string name;
  Dtype type = Dtype::U8;
  std::vector<size_t> shape;
  bool rows_vary = false;
};
// The fields an Observer puts (and the cameras' constants) for `rig` (none:
// no cameras), with or without the privileged ones, in a town of
// `light_heads` light heads: what an environment's observation space says.
std::vector<FieldSpec> observedFields(const Rig* rig, bool privileged, size_t light_heads);

}  // namespace dt
