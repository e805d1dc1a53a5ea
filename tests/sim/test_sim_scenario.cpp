// Scenario files: the four experiments parse and render; strict parsing catches typos.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "vmnav/sim/scenario.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

std::string scenario_file(const std::string& name) { return std::string(VMNAV_SCENARIO_DIR) + "/" + name; }

std::string read(const std::string& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const char* kFiles[] = {"exp1_object_5dof.json", "exp2_object_5dof_other_start.json",
                        "exp3_corridor_2dof.json", "exp4_corridor_unicycle.json"};

// Parses `text` and returns the error message (empty if none).
std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "test");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SimScenario, AllFourExperimentsParseAndShareEnoughPoints) {
  for (const char* f : kFiles) {
    SCOPED_TRACE(f);
    const Scenario sc = load_scenario(scenario_file(f));
    EXPECT_FALSE(sc.name.empty());
    EXPECT_EQ(sc.sim.dt, 0.04);
    EXPECT_EQ(sc.camera.width, 640);
    EXPECT_EQ(sc.camera.K.fx, 800);
    EXPECT_EQ(sc.nav.alpha_px, 40);
    const RenderedPath rp = render_path(sc);
    ASSERT_EQ(rp.path->image_count, static_cast<Count>(sc.key_poses.size()));
    EXPECT_EQ(validate_image_path(*rp.path), Status::Ok);
    for (Count i = 0; i < rp.path->set_count(); ++i) EXPECT_GE(rp.path->sets[i].count, 8) << "M_" << i;
    // psi_0 is (near) the initial pose: most of M_0 is in view at the start.
    EXPECT_GE(visible_fraction(sc, *rp.path, 0, sc.initial_pose), sc.nav.select_fraction);
    EXPECT_NO_THROW(make_robot(sc));
  }
  const Scenario e1 = load_scenario(scenario_file(kFiles[0]));
  EXPECT_EQ(e1.key_poses.size(), 20u);
  EXPECT_EQ(e1.scene.planes.size(), 7u);
  EXPECT_EQ(e1.nav.dof, DofSelection::NoOpticalAxisRotation);
  EXPECT_EQ(e1.robot.kind, RobotKind::FreeFlying);
  const Scenario e3 = load_scenario(scenario_file(kFiles[2]));
  EXPECT_EQ(e3.nav.dof, DofSelection::ZAndYaw);
  EXPECT_EQ(e3.robot.kind, RobotKind::Plane);
  const Scenario e4 = load_scenario(scenario_file(kFiles[3]));
  EXPECT_EQ(e4.robot.kind, RobotKind::Unicycle);
  EXPECT_DOUBLE_EQ(e4.robot.camera_offset_m, 0.3);
}

TEST(SimScenario, MinimalFileUsesTheStructDefaults) {
  const std::string minimal = R"({
    "name": "minimal",
    "camera": {},
    "scene": {"planes": [{"centre": [0, 0, 3], "normal": [0, 0, -1], "axis_u": [1, 0, 0],
                          "half_size": [1, 1], "points": {"rows": 4, "cols": 4,
                          "feature_size_m": [0.01, 0.05]}}]},
    "path": {"key_poses": [{"position": [0, 0, 0], "look_at": [0, 0, 1], "up": [0, -1, 0]},
                           {"position": [0.1, 0, 0.5], "rpy_deg": [0, -90, 0]}]},
    "initial_pose": {"position": [0, 0, 0], "look_at": [0, 0, 1], "up": [0, -1, 0]}
  })";
  const Scenario sc = parse_scenario(minimal);
  const NavigatorParams d{};
  EXPECT_EQ(sc.nav.lambda, d.lambda);
  EXPECT_EQ(sc.nav.p, d.p);
  EXPECT_EQ(sc.nav.k, d.k);
  EXPECT_EQ(sc.nav.p_theta, d.p_theta);
  EXPECT_EQ(sc.nav.dof, d.dof);
  EXPECT_EQ(sc.nav.final_threshold, d.final_threshold);
  EXPECT_EQ(sc.nav.v_max, d.v_max);
  EXPECT_EQ(sc.nav.dv_max, d.dv_max);
  EXPECT_EQ(sc.scene.points.size(), 16u);
  EXPECT_EQ(sc.scene.points[5].id, 5);
  for (const ScenePoint& p : sc.scene.points) {
    EXPECT_GE(p.size, 0.01);
    EXPECT_LE(p.size, 0.05);
  }
  EXPECT_EQ(sc.camera.min_feature_px, 0);  // off by default
  EXPECT_EQ(sc.robot.kind, RobotKind::FreeFlying);
  EXPECT_EQ(sc.sim.max_iterations, 3000);
  // rpy pitch -90 deg: looks straight up (+Z)
  EXPECT_NEAR((sc.key_poses[1].R.col(2) - Vec3(0, 0, 1)).norm(), 0, 1e-12);
  // up = -y: camera y = +y world.
  EXPECT_NEAR((sc.key_poses[0].R.col(1) - Vec3(0, 1, 0)).norm(), 0, 1e-12);
}

TEST(SimScenario, UnknownKeysAndBadValuesAreClearErrors) {
  const nlohmann::json base = nlohmann::json::parse(read(scenario_file(kFiles[0])));
  {
    auto j = base;
    j["controller"]["lamda"] = 1.0;
    const std::string e = error_of(j.dump());
    EXPECT_NE(e.find("scenario.controller"), std::string::npos) << e;
    EXPECT_NE(e.find("unknown key 'lamda'"), std::string::npos) << e;
  }
  {
    auto j = base;
    j["simulaton"] = nlohmann::json::object();
    EXPECT_NE(error_of(j.dump()).find("unknown key 'simulaton'"), std::string::npos);
  }
  {
    auto j = base;
    j["path"]["key_poses"][3]["lookat"] = {0, 0, 0};
    const std::string e = error_of(j.dump());
    EXPECT_NE(e.find("scenario.path.key_poses[3]"), std::string::npos) << e;
  }
  {
    auto j = base;
    j["scene"]["planes"][2]["points"]["colums"] = 3;
    EXPECT_NE(error_of(j.dump()).find("unknown key 'colums'"), std::string::npos);
  }
  {
    auto j = base;
    j["controller"]["dof"] = "all5";
    EXPECT_NE(error_of(j.dump()).find("unknown value 'all5'"), std::string::npos);
  }
  {
    auto j = base;
    j["robot"]["model"] = "tank";
    EXPECT_NE(error_of(j.dump()).find("scenario.robot.model"), std::string::npos);
  }
  {
    auto j = base;
    j["controller"]["lambda"] = "fast";
    EXPECT_NE(error_of(j.dump()).find("must be a number"), std::string::npos);
  }
  {
    auto j = base;
    j.erase("initial_pose");
    EXPECT_NE(error_of(j.dump()).find("scenario.initial_pose: missing"), std::string::npos);
  }
  {
    auto j = base;
    j["initial_pose"]["rpy_deg"] = {0, 0, 0};  // both look_at and rpy_deg
    EXPECT_NE(error_of(j.dump()).find("exactly one of"), std::string::npos);
  }
  EXPECT_NE(error_of("{ not json").find("JSON syntax error"), std::string::npos);
  EXPECT_THROW(load_scenario("/nonexistent/file.json"), ScenarioError);
}

// The controller's ranges are the navigator's (check_params): a value Navigator::load refuses
// is a parse error naming the key (min_visible_points 2 passed the parser's own looser rule,
// then load() failed with "invalid argument").
TEST(SimScenario, ControllerRangesAreTheNavigatorsNamed) {
  auto j = nlohmann::json::parse(read(scenario_file(kFiles[0])));
  j["controller"]["min_visible_points"] = 2;
  std::string e = error_of(j.dump());
  EXPECT_NE(e.find("scenario.controller.min_visible_points: must be in [4, kMaxPointsPerSet]"), std::string::npos) << e;
  j["controller"]["min_visible_points"] = 4;
  j["controller"]["satisfied_tolerance"] = 1.5;
  e = error_of(j.dump());
  EXPECT_NE(e.find("satisfied_tolerance: must be in [0, 1)"), std::string::npos) << e;
}

// The track continuity check's three keys: read, and their ranges explicit errors.
TEST(SimScenario, TrackContinuityKeysAreReadAndRangeChecked) {
  auto j = nlohmann::json::parse(read(scenario_file(kFiles[0])));
  j["controller"]["max_track_jump_px"] = 12.5;
  j["controller"]["max_image_speed_px_s"] = 0;
  j["controller"]["track_jump_fraction"] = 1;
  const Scenario sc = parse_scenario(j.dump(), "test");
  EXPECT_EQ(sc.nav.max_track_jump_px, 12.5);
  EXPECT_EQ(sc.nav.max_image_speed_px_s, 0);
  EXPECT_EQ(sc.nav.track_jump_fraction, 1);
  const struct {
    const char* key;
    double value;
    const char* message;
  } bad[] = {{"max_track_jump_px", -1, "must be >= 0 (0: off)"},
             {"max_image_speed_px_s", -0.5, "must be >= 0"},
             {"track_jump_fraction", 0, "must be in (0, 1]"},
             {"track_jump_fraction", 1.01, "must be in (0, 1]"}};
  for (const auto& b : bad) {
    auto k = j;
    k["controller"][b.key] = b.value;
    const std::string e = error_of(k.dump());
    EXPECT_NE(e.find(std::string(b.key) + ": " + b.message), std::string::npos) << e;
  }
}

// Found by fuzzing: values the JSON library cannot represent, integers wider than the field
// and grids whose size overflows are errors, not escaped exceptions or wrapped values.
TEST(SimScenario, OutOfRangeNumbersAreErrorsNotWrappedOrThrownThrough) {
  const std::string text = read(scenario_file(kFiles[0]));
  const nlohmann::json base = nlohmann::json::parse(text);
  {
    // 1e400 does not fit a double: the library throws out_of_range.406 while parsing.
    std::string t = text;
    const std::size_t brace = t.find('{');
    t.insert(brace + 1, "\"comment\": 1e400, ");
    const std::string e = error_of(t);
    EXPECT_NE(e.find("JSON value error"), std::string::npos) << e;
  }
  {
    auto j = base;
    j["controller"]["resume_good_ticks"] = 4294967297LL;  // 2^32 + 1: would be read as 1
    const std::string e = error_of(j.dump());
    EXPECT_NE(e.find("resume_good_ticks"), std::string::npos) << e;
    EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  }
  {
    auto j = base;
    j["simulation"]["max_iterations"] = 18446744073709551615ULL;  // above LLONG_MAX
    EXPECT_NE(error_of(j.dump()).find("out of range"), std::string::npos);
  }
  {
    auto j = base;
    j["scene"]["planes"][0]["points"]["layout"] = "grid";
    j["scene"]["planes"][0]["points"]["rows"] = 4294967296LL;
    j["scene"]["planes"][0]["points"]["cols"] = 4294967296LL;  // rows * cols overflows int64
    EXPECT_NE(error_of(j.dump()).find("rows * cols <= 10000"), std::string::npos);
  }
}

TEST(SimScenario, TooFewSharedPointsIsReported) {
  nlohmann::json j = nlohmann::json::parse(read(scenario_file(kFiles[0])));
  // Teleport psi_5 far away: M_4 and M_5 lose their points.
  j["path"]["key_poses"][5] = {{"position", {0, -3.0, 5.0}}, {"look_at", {0, -2.0, 5.0}}};
  const Scenario sc = parse_scenario(j.dump());
  try {
    render_path(sc);
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("M_4"), std::string::npos) << m;
    EXPECT_NE(m.find("M_5"), std::string::npos) << m;
  }
}

// "faults" (issue 7): every field is read; unknown types and bad values are errors.
TEST(SimScenario, FaultsBlockIsParsedStrictly) {
  const nlohmann::json base = nlohmann::json::parse(read(scenario_file(kFiles[0])));
  auto j = base;
  j["faults"] = nlohmann::json::parse(R"({
    "seed": 42,
    "feature_source": [{"type": "stuck", "start_s": 8, "duration_s": 2},
                       {"type": "intermittent", "start_s": 20, "rate": 0.25}],
    "can_port": [{"type": "bus_off", "start_s": 5, "duration_s": 1},
                 {"type": "delayed", "start_s": 30, "duration_s": 1, "delay_s": 0.08}],
    "tick_delays": [{"start_s": 12, "duration_s": 0.5, "delay_s": 0.05}],
    "clock_jumps": [{"at_s": 15, "jump_s": -1.5}],
    "robot_bumps": [{"at_s": 8, "rotation_rad": [0, 0.15, 0]}, {"at_s": 9, "translation_m": [0.1, 0, -0.2]}],
    "operator_rearms_s": [10, 11.5]})");
  const Scenario sc = parse_scenario(j.dump(), "test");
  EXPECT_EQ(sc.faults.seed, 42u);
  ASSERT_EQ(sc.faults.feature_source.size(), 2u);
  EXPECT_EQ(sc.faults.feature_source[0].type, FailureType::Stuck);
  EXPECT_TRUE(sc.faults.feature_source[0].active(9.9));
  EXPECT_FALSE(sc.faults.feature_source[0].active(10.0));
  EXPECT_EQ(sc.faults.feature_source[1].type, FailureType::Intermittent);
  EXPECT_DOUBLE_EQ(sc.faults.feature_source[1].rate, 0.25);
  EXPECT_TRUE(sc.faults.feature_source[1].active(1e6));  // duration 0: until the end
  ASSERT_EQ(sc.faults.can_port.size(), 2u);
  EXPECT_EQ(sc.faults.can_port[0].type, FailureType::BusOff);
  EXPECT_DOUBLE_EQ(sc.faults.can_port[1].delay_s, 0.08);
  ASSERT_EQ(sc.faults.tick_delays.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.faults.tick_delays[0].delay_s, 0.05);
  ASSERT_EQ(sc.faults.clock_jumps.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.faults.clock_jumps[0].jump_s, -1.5);
  ASSERT_EQ(sc.faults.robot_bumps.size(), 2u);
  EXPECT_DOUBLE_EQ(sc.faults.robot_bumps[0].at_s, 8);
  EXPECT_EQ(sc.faults.robot_bumps[0].displacement, (Vec6() << 0, 0, 0, 0, 0.15, 0).finished());
  EXPECT_EQ(sc.faults.robot_bumps[1].displacement, (Vec6() << 0.1, 0, -0.2, 0, 0, 0).finished());
  ASSERT_EQ(sc.faults.operator_rearms_s.size(), 2u);
  EXPECT_DOUBLE_EQ(sc.faults.operator_rearms_s[1], 11.5);
  EXPECT_TRUE(parse_scenario(base.dump(), "test").faults.empty());

  auto bad = [&](const char* faults_json) {
    auto b = base;
    b["faults"] = nlohmann::json::parse(faults_json);
    return error_of(b.dump());
  };
  EXPECT_NE(bad(R"({"feature_source": [{"type": "flaky"}]})").find("unknown value 'flaky'"), std::string::npos);
  EXPECT_NE(bad(R"({"feature_source": [{"type": "bus_off"}]})").find("CAN port failure"), std::string::npos);
  EXPECT_NE(bad(R"({"can_port": [{"type": "off", "rate": 2}]})").find("rate"), std::string::npos);
  EXPECT_NE(bad(R"({"can_port": [{"type": "off", "durration_s": 2}]})").find("unknown key 'durration_s'"),
            std::string::npos);
  EXPECT_NE(bad(R"({"tick_delays": [{"start_s": 1}]})").find("delay_s: missing"), std::string::npos);
  EXPECT_NE(bad(R"({"clock_jumps": {}})").find("must be an array"), std::string::npos);
  EXPECT_NE(bad(R"({"robot_bumps": [{"rotation_rad": [0, 1, 0]}]})").find("at_s: missing"), std::string::npos);
  EXPECT_NE(bad(R"({"robot_bumps": [{"at_s": 1, "rotation_rad": [0, 1]}]})").find("3 numbers"), std::string::npos);
  EXPECT_NE(bad(R"({"robot_bumps": [{"at_s": -1}]})").find("at_s: must be >= 0"), std::string::npos);
  EXPECT_NE(bad(R"({"robot_bumps": [{"at_s": 1, "yaw": 1}]})").find("unknown key 'yaw'"), std::string::npos);
  EXPECT_NE(bad(R"({"operator_rearms_s": [1, -2]})").find("element 1 must be a time >= 0"), std::string::npos);
  EXPECT_NE(bad(R"({"operator_rearms_s": 3})").find("must be an array"), std::string::npos);
}

// A key given twice in one object is an error naming the key and the object (nlohmann::json
// keeps the last one: "max_iterations": 5 then 4000 ran 4000, the 5 silently lost).
TEST(SimScenario, DuplicateKeysAreRefusedWithTheirPath) {
  const std::string text = read(scenario_file(kFiles[0]));
  auto with = [&](const std::string& anchor, const std::string& insert) {
    std::string t = text;
    const std::size_t at = t.find(anchor);
    EXPECT_NE(at, std::string::npos) << anchor;
    t.insert(at + anchor.size(), insert);
    return error_of(t);
  };
  {  // nested
    const std::string e = with("\"simulation\": {", "\"max_iterations\": 5, ");
    EXPECT_NE(e.find("scenario.simulation: key 'max_iterations' given twice"), std::string::npos) << e;
  }
  {  // top level
    const std::string e = with("{", "\"name\": \"first\", ");
    EXPECT_NE(e.find("scenario: key 'name' given twice"), std::string::npos) << e;
  }
  {  // in an array element: the path names the element
    const std::string e = with("\"planes\": [\n      {", "\"name\": \"again\", ");
    EXPECT_NE(e.find("scenario.scene.planes[0]: key 'name' given twice"), std::string::npos) << e;
  }
  {  // the third key pose (elements holding arrays and objects before it): the index is right
    std::string t = text;
    std::size_t at = t.find("\"key_poses\"");
    for (int k = 0; k < 3; ++k) at = t.find("\"position\"", at + 1);
    ASSERT_NE(at, std::string::npos);
    t.insert(at, "\"position\": [0, 0, 0], ");
    const std::string e = error_of(t);
    EXPECT_NE(e.find("scenario.path.key_poses[2]: key 'position' given twice"), std::string::npos) << e;
  }
  // The same key in different objects is fine: every provided scenario parses.
  for (const char* f : kFiles) EXPECT_EQ(error_of(read(scenario_file(f))), "") << f;
}

// memory.query defaults to memory.keypoints, whole: a "query" section without "seed" keeps the
// keypoints' seed (it was cut to 47 bits, and exp1 with seed 2^50 + 5 no longer localized).
TEST(SimScenario, QueryWithoutSeedKeepsTheKeypointsSeed) {
  nlohmann::json j = nlohmann::json::parse(read(scenario_file(kFiles[0])));
  const std::uint64_t big = (1ull << 50) + 5;
  j["memory"]["keypoints"]["seed"] = big;
  const Scenario without = parse_scenario(j.dump(), "test");
  j["memory"]["query"] = nlohmann::json::parse(R"({"flipped_bits": 8})");  // the value it had
  const Scenario with = parse_scenario(j.dump(), "test");
  EXPECT_EQ(without.memory.keypoints.seed, big);
  EXPECT_EQ(without.memory.query.seed, big);
  EXPECT_EQ(with.memory.query.seed, without.memory.query.seed);
  EXPECT_EQ(with.memory.query.flipped_bits, without.memory.query.flipped_bits);
  j["memory"]["query"]["seed"] = 3;  // given: used
  EXPECT_EQ(parse_scenario(j.dump(), "test").memory.query.seed, 3u);
  // The range is [0, 2^63 - 1]: beyond it an error, not a truncated seed.
  j["memory"]["query"]["seed"] = 1ull << 63;
  const std::string e = error_of(j.dump());
  EXPECT_NE(e.find("scenario.memory.query.seed: out of range"), std::string::npos) << e;
  j["memory"]["query"]["seed"] = -1;
  EXPECT_NE(error_of(j.dump()).find("scenario.memory.query.seed: must be >= 0"), std::string::npos);
}
