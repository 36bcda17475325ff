// The closed-loop BEV IoU (eval/bev_iou.h): an agent whose belief is the
// ground truth scores 1 on the classes in view, one that believes in nothing
// scores 0, imagined ticks are counted apart; and the one-class-per-pixel map
// it compares (world/bev.h bevClassMap) keeps the highest class, max-pooled.
#include <gtest/gtest.h>

#include "agents/episode.h"
#include "agents/scenario.h"
#include "eval/bev_iou.h"
#include "world/bev.h"
#include "world/towns/town_catalog.h"

namespace dt {
namespace {

TEST(BevClassMap, HighestClassMaxPooled) {
  BevLabel l;
  l.bits.assign(kBevSize * kBevSize, 0);
  l.bits[0] = (1 << kBevRoad) | (1 << kBevVehicle);  // (0, 0): vehicle over road
  l.bits[1] = 1 << kBevRoad;                         // (0, 1)
  l.bits[kBevSize * 2 + 2] = 1 << kBevLaneMarking;   // (2, 2)
  const std::vector<uint8_t> full = bevClassMap(l, kBevSize);
  EXPECT_EQ(full[0], kBevVehicle);
  EXPECT_EQ(full[1], kBevRoad);
  EXPECT_EQ(full[2], kBevBackground);
  const std::vector<uint8_t> half = bevClassMap(l, kBevSize / 2);
  ASSERT_EQ(half.size(), static_cast<size_t>(96 * 96));
  EXPECT_EQ(half[0], kBevVehicle);  // the 2 x 2 block holds a vehicle
  EXPECT_EQ(half[96 + 1], kBevLaneMarking);
  EXPECT_EQ(half[2], kBevBackground);
  EXPECT_THROW(bevClassMap(l, 100), std::invalid_argument);
}

// Stands still (no traffic: the scene does not change) and believes `mode`:
// the label itself, or background everywhere; every second step "imagined".
class Believer : public Agent {
 public:
  Believer(const TownPtr& town, bool truthful) : bev_(town), truthful_(truthful) {}
  std::string name() const override { return "believer"; }
  VehicleControl act(const World& world, int vehicle) override {
    view_.bev_size = 96;
    view_.bev_classes =
        truthful_
            ? bevClassMap(bev_.label(world.snapshot(), poseOf(world.actor(vehicle)), vehicle), 96)
            : std::vector<uint8_t>(96 * 96, kBevBackground);
    view_.imagined = steps_++ % 2 == 1;
    VehicleControl c;
    c.brake = 1;
    return c;
  }
  void keepView() override { kept_ = true; }
  const AgentView* belief() const override { return kept_ ? &view_ : nullptr; }

 private:
  BevRenderer bev_;
  bool truthful_;
  bool kept_ = false;
  int steps_ = 0;
  AgentView view_;
};

BevIou drive(bool truthful) {
  const TownPtr town = makeTown("Harbor");
  ScenarioSpec ss;
  ss.route_seed = 2;
  ss.min_route_m = 100;
  ss.max_route_m = 300;
  Scenario sc(town, ss);
  Believer agent(town, truthful);
  BevIouSink sink(town, agent);
  runEpisode(sc.world(), {sc.ego(), &agent}, sc.others(), {&sink}, 10, sc.controllers());
  return sink.result();
}

TEST(BevIou, TheTruthScoresOneAndNothingScoresZero) {
  const BevIou truth = drive(true), none = drive(false);
  EXPECT_EQ(truth.ticks, 10u);
  EXPECT_EQ(truth.imagined_ticks, 5u);
  const std::vector<double> t = truth.iou(), ti = truth.iou(true), n = none.iou();
  ASSERT_EQ(t.size(), 4u);  // road, lane marking, vehicle, pedestrian
  EXPECT_GT(truth.uni[0], 0);
  EXPECT_NEAR(t[0], 1.0, 1e-9);  // road
  EXPECT_NEAR(t[1], 1.0, 1e-9);  // lane marking
  EXPECT_NEAR(ti[0], 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(truth.uni[2], 0);  // no vehicle in view: IoU reported as 0
  EXPECT_EQ(t[2], 0.0);
  EXPECT_EQ(n[0], 0.0);
  EXPECT_DOUBLE_EQ(none.uni[0], truth.uni[0]);  // the union is then the road itself
  BevIou sum = truth;
  sum.add(none);
  EXPECT_NEAR(sum.iou()[0], 0.5, 1e-9);
}

}  // namespace
}  // namespace dt
