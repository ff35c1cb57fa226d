// The recorder (daemon/recording/recorder.h), the bag layer under it (bag_io.h) and the replay index
// (replay.h): what goes in comes back out, drops are counted and never block, a client's
// descriptor is checked and written whole, the size cap holds, and a replay that needs what the
// recording lacks names it and the nearest recorded one.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "recording/bag_io.h"
#include "recording/recorder.h"
#include "recording/replay.h"

namespace saccade::daemon {
namespace {

namespace fs = std::filesystem;

struct Tmp {
  Tmp() {
    char t[] = "/tmp/saccade-rec-XXXXXX";
    path = ::mkdtemp(t);
  }
  ~Tmp() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& n) const { return path + "/" + n; }
  std::string path;
};

std::vector<bag::Message> readBag(const std::string& path) {
  std::vector<bag::Message> out;
  const std::string e = bag::readAll(path, out);
  EXPECT_EQ(e, "");
  return out;
}

std::size_t count(const std::vector<bag::Message>& all, const std::string& topic) {
  std::size_t n = 0;
  for (const auto& m : all) n += m.topic == topic;
  return n;
}

cv::Mat noise(int w, int h, int seed) {
  cv::Mat m(h, w, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

TEST(BagIo, WhatIsWrittenIsReadBackWithItsTypeStampAndSequence) {
  Tmp tmp;
  const std::string path = tmp.file("t.bag");
  const cv::Mat img = noise(32, 24, 1);
  {
    bag::Writer w;
    ASSERT_EQ(w.open(path), "");
    ASSERT_EQ(w.image("/img", 1.5, 7, "cam", img.cols, img.rows, 3, img.data, img.step[0]), "");
    ASSERT_EQ(w.joints("/js", 2.0, 8, {"pan", "tilt"}, {0.25, -0.5}, {1.0, 2.0}), "");
    ASSERT_EQ(w.text("/txt", 2.5, "{\"a\":1}"), "");
    ASSERT_EQ(w.compressed("/c", 0.0, 0, "s", "png", {1, 2, 3}), "");
    ASSERT_EQ(w.close(), "");
  }
  const auto all = readBag(path);
  ASSERT_EQ(all.size(), 4u);
  // Time order: the compressed message at t = 0 (stored as ros::TIME_MIN) first.
  EXPECT_EQ(all[0].topic, "/c");
  EXPECT_EQ(all[0].type, "sensor_msgs/CompressedImage");
  EXPECT_EQ(all[0].format, "png");
  EXPECT_EQ(all[0].data, (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ(all[1].type, "sensor_msgs/Image");
  EXPECT_EQ(all[1].seq, 7u);
  EXPECT_EQ(all[1].frame_id, "cam");
  EXPECT_EQ(all[1].encoding, "bgr8");
  EXPECT_DOUBLE_EQ(all[1].t, 1.5);
  ASSERT_EQ(all[1].data.size(), img.total() * 3);
  EXPECT_EQ(0, std::memcmp(all[1].data.data(), img.data, all[1].data.size()));
  EXPECT_EQ(all[2].type, "sensor_msgs/JointState");
  EXPECT_EQ(all[2].names, (std::vector<std::string>{"pan", "tilt"}));
  EXPECT_EQ(all[2].position, (std::vector<double>{0.25, -0.5}));
  EXPECT_EQ(all[2].velocity, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(all[3].type, "std_msgs/String");
  EXPECT_EQ(all[3].text, "{\"a\":1}");
}

TEST(BagIo, ANonBagIsAnErrorNotACrash) {
  Tmp tmp;
  std::ofstream(tmp.file("x.bag")) << "not a bag at all";
  std::vector<bag::Message> out;
  EXPECT_NE(bag::readAll(tmp.file("x.bag"), out), "");
  EXPECT_NE(bag::readAll(tmp.file("missing.bag"), out), "");
  bag::Writer w;
  EXPECT_NE(w.open(tmp.file("no/such/folder/x.bag")), "");
}

TEST(Recorder, AFullQueueDropsAndCountsInsteadOfWaiting) {
  Tmp tmp;
  Recorder rec(2);  // two images in flight at most
  RecordTarget t;
  t.path = t.shown = tmp.file("r.bag");
  ASSERT_EQ(rec.start(std::move(t)), "");
  const cv::Mat l = noise(640, 480, 2), r = noise(640, 480, 3);
  const int n = 200;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) rec.wide(l, r, i * 0.01, static_cast<std::uint32_t>(i + 1), 90.0);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const RecordStats s = rec.stop();
  EXPECT_GT(s.dropped, 0u) << "200 incompressible pairs into 2 slots at memcpy speed";
  EXPECT_EQ(s.error, "");
  // Each kept pair is three messages (left, right, base_yaw); nothing else went missing.
  EXPECT_EQ(s.messages, 3 * (n - s.dropped));
  const auto all = readBag(s.file);
  EXPECT_EQ(count(all, topics::kWideLeft), n - s.dropped);
  EXPECT_EQ(count(all, topics::kWideRight), n - s.dropped);
  // The producer only copied: far less than writing 200 pairs would take.
  EXPECT_LT(ms / n, 20.0);
  EXPECT_EQ(rec.droppedTotal(), s.dropped);
}

TEST(Recorder, LosslessWaitsAndKeepsEveryMessageInOrder) {
  Tmp tmp;
  Recorder rec(2);
  RecordTarget t;
  t.path = t.shown = tmp.file("r.bag");
  ASSERT_EQ(rec.start(std::move(t), true), "");
  const cv::Mat l = noise(320, 240, 4);
  for (int i = 0; i < 50; ++i) {
    rec.wide(l, l, 1 + i * 0.1, static_cast<std::uint32_t>(i + 1), 180.0);
    rec.panTilt(topics::kPtuJoints, 1 + i * 0.1, 0, i, -i);
  }
  rec.text(topics::kEvents, 9.0, "{\"event\":\"done\"}");
  const RecordStats s = rec.stop();
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_EQ(s.messages, 50u * 4 + 1);
  const auto all = readBag(s.file);
  ASSERT_EQ(count(all, topics::kWideJoints), 50u);
  double last = 0;
  for (const auto& m : all) {
    EXPECT_GE(m.t, last);
    last = m.t;
    if (m.topic == topics::kWideJoints) {
      EXPECT_NEAR(m.position.at(0), 3.14159265358979323846, 1e-12);
    }
  }
  EXPECT_EQ(all.back().text, "{\"event\":\"done\"}");
}

TEST(Recorder, NothingIsRecordedWhileStoppedAndASecondStartIsRefused) {
  Tmp tmp;
  Recorder rec;
  rec.text(topics::kEvents, 1, "lost");  // no recording: nothing happens, nothing is counted
  EXPECT_EQ(rec.droppedTotal(), 0u);
  RecordTarget a, b;
  a.path = a.shown = tmp.file("a.bag");
  b.path = b.shown = tmp.file("b.bag");
  ASSERT_EQ(rec.start(std::move(a)), "");
  EXPECT_NE(rec.start(std::move(b)).find("a recording is running"), std::string::npos);
  EXPECT_FALSE(fs::exists(tmp.file("b.bag")));
  EXPECT_TRUE(rec.stop().error.empty());
  EXPECT_FALSE(rec.on());
}

TEST(Recorder, AClientsDescriptorIsCheckedAndGetsTheWholeBagAtStop) {
  auto problem = [](const Status& s) { return s.ok() ? std::string() : s.error().message; };
  Tmp tmp;
  const std::string client = tmp.file("client.bag");
  std::ofstream(client) << std::string(100000, 'x');  // an old, longer file: replaced whole
  const int ro = ::open(client.c_str(), O_RDONLY);
  EXPECT_NE(problem(recordDescriptorProblem(ro, "client.bag")).find("not open for writing"), std::string::npos);
  ::close(ro);
  const int dir = ::open(tmp.path.c_str(), O_RDONLY | O_DIRECTORY);
  EXPECT_NE(problem(recordDescriptorProblem(dir, "d")).find("not a regular file"), std::string::npos);
  ::close(dir);
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  EXPECT_NE(problem(recordDescriptorProblem(p[1], "pipe")).find("not a regular file"), std::string::npos);
  ::close(p[0]);
  ::close(p[1]);
  EXPECT_FALSE(recordDescriptorProblem(12345, "closed").ok());
  // The client's descriptor is the request's: bad_request.
  EXPECT_EQ(recordDescriptorProblem(12345, "closed").error().code, ErrorCode::BadRequest);

  const int wfd = ::open(client.c_str(), O_WRONLY);
  ASSERT_TRUE(recordDescriptorProblem(wfd, "client.bag").ok());
  RecordTarget t;
  t.shown = "client.bag";
  t.copy_to = std::make_shared<const UniqueFd>(wfd);
  ASSERT_TRUE(makeSpool(tmp.path, t).ok());
  Recorder rec;
  ASSERT_EQ(rec.start(std::move(t)), "");
  rec.text(topics::kEvents, 1.0, "{\"event\":\"search\"}");
  const RecordStats s = rec.stop();
  EXPECT_EQ(s.error, "");
  EXPECT_EQ(s.file, "client.bag");
  EXPECT_EQ(s.bytes, fs::file_size(client));
  const auto all = readBag(client);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].text, "{\"event\":\"search\"}");
  // The spool was unnamed: nothing of it is left in the folder.
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(tmp.path)) entries += e.path().filename() != "client.bag";
  EXPECT_EQ(entries, 0u);
  EXPECT_FALSE(makeSpool(tmp.file("missing"), t).ok());
  EXPECT_EQ(makeSpool(tmp.file("missing"), t).error().code, ErrorCode::IoError);
}

TEST(Recorder, TheSizeCapStopsWritingWithAReasonAndLeavesAReadableBag) {
  Tmp tmp;
  Recorder rec(4);
  RecordTarget t;
  t.path = t.shown = tmp.file("cap.bag");
  t.max_bytes = 3u << 20;
  ASSERT_EQ(rec.start(std::move(t), true), "");
  for (int i = 0; i < 20; ++i) {
    const cv::Mat m = noise(640, 480, 10 + i);  // 0.9 MB a frame, incompressible
    rec.wide(m, m, 1 + i, static_cast<std::uint32_t>(i + 1), 0);
  }
  const RecordStats s = rec.stop();
  EXPECT_NE(s.error.find("size cap"), std::string::npos) << s.error;
  EXPECT_GT(s.dropped, 0u);
  const auto all = readBag(s.file);
  EXPECT_GT(count(all, topics::kWideLeft), 0u);
  EXPECT_LT(count(all, topics::kWideLeft), 20u);
  // Pairs are written whole or not at all, and the closed file is within the cap, not a chunk
  // past it.
  EXPECT_EQ(count(all, topics::kWideLeft), count(all, topics::kWideRight));
  EXPECT_LE(fs::file_size(s.file), 3u << 20);
  EXPECT_EQ(s.bytes, fs::file_size(s.file));
}

// Many small messages, which the chunks compress well, alone and with images that do not: the
// bound each write is checked against keeps every closed bag within its cap, and not far below
// it.
TEST(Recorder, TheSizeCapHoldsExactlyForSmallAndLargeMessages) {
  Tmp tmp;
  for (const std::uint64_t cap : {std::uint64_t{1} << 20, std::uint64_t{5} << 20}) {
    Recorder rec(4);
    RecordTarget t;
    t.path = t.shown = tmp.file("small-" + std::to_string(cap) + ".bag");
    t.max_bytes = cap;
    ASSERT_EQ(rec.start(std::move(t), true), "");
    for (int i = 0; i < 40000; ++i) {
      rec.panTilt(topics::kPtuJoints, 0.01 * i, static_cast<std::uint32_t>(i), 0.1 * i, -0.05 * i, 1.0, 2.0);
      if (i % 100 == 0) rec.text(topics::kEvents, 0.01 * i, "{\"event\":\"fixation\",\"n\":" + std::to_string(i) + "}");
      if (cap > (1u << 20) && i % 5000 == 2500) {
        const cv::Mat m = noise(640, 480, i);
        rec.wide(m, m, 0.01 * i, static_cast<std::uint32_t>(i + 1), 0);
      }
    }
    const RecordStats s = rec.stop();
    EXPECT_NE(s.error.find("size cap"), std::string::npos) << s.error;
    EXPECT_LE(fs::file_size(s.file), cap);
    EXPECT_GT(fs::file_size(s.file), cap / 2) << "the bound is far too cautious";
    const auto all = readBag(s.file);
    EXPECT_GT(all.size(), 1000u);
    EXPECT_EQ(count(all, topics::kWideLeft), count(all, topics::kWideRight));
  }
}

// A full disk: a 2 MiB tmpfs in a mount namespace of a child (root only; skipped elsewhere).
TEST(Recorder, AFullDiskStopsTheRecordingWithAReasonAndNothingCrashes) {
  Tmp tmp;
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::unshare(CLONE_NEWNS) != 0 || ::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
        ::mount("tmpfs", tmp.path.c_str(), "tmpfs", 0, "size=2m") != 0)
      ::_exit(77);
    Recorder rec(4);
    RecordTarget t;
    t.path = t.shown = tmp.file("full.bag");
    if (!rec.start(std::move(t), true).empty()) ::_exit(2);
    for (int i = 0; i < 10; ++i) {
      const cv::Mat m = noise(640, 480, 40 + i);
      rec.wide(m, m, 1 + i, static_cast<std::uint32_t>(i + 1), 0);
    }
    const RecordStats s = rec.stop();
    std::fprintf(stderr, "full disk: %s (%llu messages, %llu dropped)\n", s.error.c_str(),
                 static_cast<unsigned long long>(s.messages), static_cast<unsigned long long>(s.dropped));
    ::_exit(s.error.empty() ? 3 : (s.dropped > 0 ? 0 : 4));
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the recorder crashed on a full disk";
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "no mount namespace here (needs root)";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: start failed, 3: no error reported, 4: nothing counted as dropped";
}

TEST(Recorder, PruningRemovesTheOldestBagsUntilUnderTheCapAndKeepsTheCurrentOne) {
  Tmp tmp;
  auto make = [&](const std::string& name, std::size_t bytes, int age_s) {
    std::ofstream(tmp.file(name)) << std::string(bytes, 'b');
    fs::last_write_time(tmp.file(name), fs::file_time_type::clock::now() - std::chrono::seconds(age_s));
  };
  make("a.bag", 400, 30);
  make("b.bag", 400, 20);
  make("c.bag", 400, 10);
  make("notes.txt", 5000, 40);  // not a recording: never counted or removed
  const auto removed = pruneRecordings(tmp.path, 900, tmp.file("a.bag"));
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_EQ(fs::path(removed[0]).filename(), "b.bag");
  EXPECT_TRUE(fs::exists(tmp.file("a.bag")));
  EXPECT_TRUE(fs::exists(tmp.file("c.bag")));
  EXPECT_TRUE(fs::exists(tmp.file("notes.txt")));
  EXPECT_EQ(pruneRecordings(tmp.path, 1u << 20, "").size(), 0u);
}

// A small recording by hand: one pair at heading 0, one move to pan 10 tilt 5 and its frame.
std::string writeTinyRecording(const Tmp& tmp) {
  const std::string path = tmp.file("tiny.bag");
  bag::Writer w;
  EXPECT_EQ(w.open(path), "");
  geometry::StereoRig rig;
  geometry::PanTiltKinematics k;
  pantilt::PtuLimits lim;
  const nlohmann::json meta = {{"request", {{"count", 2}, {"strategy", "B1T1K1"}}},
                               {"views_deg", {0.0, 90.0}},
                               {"sample_grey", false},
                               {"geometry", geometryJson(rig, k, lim)}};
  EXPECT_EQ(w.text(topics::kMetadata, 0.1, meta.dump()), "");
  std::vector<std::uint8_t> png;
  cv::imencode(".png", noise(16, 16, 5), png);
  EXPECT_EQ(w.compressed(topics::kSample, 0.1, 0, "sample", "png", png), "");
  const cv::Mat l = noise(64, 48, 6), r = noise(64, 48, 7), tele = noise(32, 24, 8);
  EXPECT_EQ(w.image(topics::kWideLeft, 1, 1, "", l.cols, l.rows, 3, l.data, l.step[0]), "");
  EXPECT_EQ(w.image(topics::kWideRight, 1, 1, "", r.cols, r.rows, 3, r.data, r.step[0]), "");
  EXPECT_EQ(w.joints(topics::kWideJoints, 1, 1, {"base_yaw"}, {0.0}), "");
  const double rad = 3.14159265358979323846 / 180;
  EXPECT_EQ(w.joints(topics::kPtuCommand, 2, 3, {"pan", "tilt"}, {10 * rad, 5 * rad}), "");
  EXPECT_EQ(w.joints(topics::kPtuArrived, 2.5, 3, {"pan", "tilt"}, {10.02 * rad, 4.99 * rad}), "");
  EXPECT_EQ(w.image(topics::kTele, 3, 3, "", tele.cols, tele.rows, 3, tele.data, tele.step[0]), "");
  EXPECT_EQ(w.close(), "");
  return path;
}

TEST(Replay, GivesTheRecordedFramesAndNamesWhatItLacksWithTheNearestRecorded) {
  Tmp tmp;
  std::shared_ptr<Replay> rp;
  ASSERT_EQ(Replay::load(writeTinyRecording(tmp), rp), "");
  EXPECT_EQ(rp->count(), 2);
  EXPECT_EQ(rp->strategy(), "B1T1K1");
  EXPECT_EQ(rp->views(), (std::vector<double>{0.0, 90.0}));
  EXPECT_EQ(rp->wideSize(), cv::Size(64, 48));
  // The sample's recorded bytes are readable under its path.
  EXPECT_EQ(cv::imread(rp->samplePath()).size(), cv::Size(16, 16));

  cv::Mat l, r, t;
  EXPECT_EQ(rp->nextWide(0.0, l, r), "");
  EXPECT_EQ(cv::norm(l, noise(64, 48, 6), cv::NORM_INF), 0.0);
  EXPECT_NE(rp->nextWide(0.0, l, r).find("no more wide pairs at heading 0.00"), std::string::npos);
  const std::string no_view = rp->nextWide(90.0, l, r);
  EXPECT_NE(no_view.find("no wide pair recorded at heading 90.00 deg; the nearest recorded heading is 0.00"),
            std::string::npos)
      << no_view;

  auto m = rp->move(10.0, 5.0);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->pan_deg, 10.02, 1e-9);  // where the recorded move arrived
  EXPECT_NEAR(m->tilt_deg, 4.99, 1e-9);
  EXPECT_NEAR(m->duration_s, 0.5, 1e-9);
  EXPECT_EQ(rp->nextTele(t), "");
  EXPECT_EQ(cv::norm(t, noise(32, 24, 8), cv::NORM_INF), 0.0);
  EXPECT_NE(rp->nextTele(t).find("no more telephoto frames after the move to pan 10.00 tilt 5.00"), std::string::npos);

  EXPECT_FALSE(rp->move(20.0, 5.0).has_value());
  const std::string missing = rp->nextTele(t);
  EXPECT_NE(missing.find("no telephoto frame recorded at pan 20.00 tilt 5.00"), std::string::npos) << missing;
  EXPECT_NE(missing.find("nearest recorded fixation is pan 10.00 tilt 5.00"), std::string::npos) << missing;
  // A move is replayed once: the same target again has no recording left.
  EXPECT_FALSE(rp->move(10.0, 5.0).has_value());
}

TEST(Replay, ABagWithoutASearchIsRefusedWithAReason) {
  Tmp tmp;
  {
    bag::Writer w;
    ASSERT_EQ(w.open(tmp.file("empty.bag")), "");
    ASSERT_EQ(w.text(topics::kEvents, 1, "{}"), "");
  }
  std::shared_ptr<Replay> rp;
  EXPECT_NE(Replay::load(tmp.file("empty.bag"), rp).find("no search in it"), std::string::npos);
  EXPECT_FALSE(rp);
}

}  // namespace
}  // namespace saccade::daemon
