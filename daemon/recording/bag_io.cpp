// ROS 1 bags through librosbag-storage (see bag_io.h). Built as C++17: the generated message
// headers of Debian's libsensor-msgs-dev use std::allocator<void>::rebind, gone in C++20.
#include "recording/bag_io.h"

#include <algorithm>
#include <exception>

#include <fcntl.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <unistd.h>

namespace saccade::bag {

namespace {

// rosbag refuses times before ros::TIME_MIN (1 ns): a world clock starts at 0.
ros::Time stamp(double t) {
  if (!(t > 1e-9)) return ros::TIME_MIN;
  return ros::Time(t);
}

std_msgs::Header header(double t, std::uint32_t seq, const std::string& frame_id) {
  std_msgs::Header h;
  h.seq = seq;
  h.stamp = stamp(t);
  h.frame_id = frame_id;
  return h;
}

}  // namespace

// Sizes for Writer::sizeBoundAfter, in bytes. A message data record's header (op, conn, time
// fields with their lengths) and data length take 46; a connection record holds the topic, type,
// md5sum and message definition (the longest of the four types', sensor_msgs/Image's, is 2.5 KB)
// and is written twice, in the chunk that first uses it and in the index; a chunk record's header
// (op, compression, size) and each of its per-connection index records (header plus 12 bytes a
// message) and chunk-info entries are below the allowances here.
constexpr std::uint64_t kRecordHeader = 64;
constexpr std::uint64_t kIndexEntry = 12;
constexpr std::uint64_t kChunkOverhead = 128;
constexpr std::uint64_t kPerConnectionPerChunk = 64 + 16;
constexpr std::uint64_t kTopicAllowance = 256;  // topic name, callerid, latching fields

std::uint64_t longestDefinition() {
  static const std::uint64_t n =
      std::max({std::string(ros::message_traits::definition<sensor_msgs::Image>()).size(),
                std::string(ros::message_traits::definition<sensor_msgs::CompressedImage>()).size(),
                std::string(ros::message_traits::definition<sensor_msgs::JointState>()).size(),
                std::string(ros::message_traits::definition<std_msgs::String>()).size()});
  return n;
}

// LZ4's bound for n bytes (LZ4_COMPRESSBOUND) and the chunk's own record around them.
std::uint64_t chunkBound(std::uint64_t n) { return n + n / 255 + 16 + kChunkOverhead; }

struct Writer::Impl {
  std::unique_ptr<rosbag::Bag> bag = std::make_unique<rosbag::Bag>();
  std::string path;
  bool open = false;
  bool failed = false;  // a write failed (a full disk): the bag cannot be finished
  // What sizeBoundAfter counts: the open chunk's uncompressed bytes and messages (known from
  // what was written since the file last grew), the chunks flushed, the topics seen.
  std::uint64_t flushed = 0, pending = 0, pending_messages = 0, chunks = 0;
  std::vector<std::string> topics;

  std::uint64_t connectionRecord() const { return 2 * (longestDefinition() + kTopicAllowance); }
  // The index close() writes: every connection record again and one chunk-info record a chunk.
  std::uint64_t closeBound(std::uint64_t connections, std::uint64_t chunk_count) const {
    return connections * (longestDefinition() + kTopicAllowance) +
           chunk_count * (kChunkOverhead + connections * kPerConnectionPerChunk);
  }

  // rosbag::Bag's destructor closes the bag, and throws (std::terminate) when that write fails
  // too. After a failed write the space is given back (the file cut to nothing) so that the
  // close can write its index, and the bag is closed; should even that fail, it is left
  // allocated rather than destroyed.
  void abandon() {
    if (const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC); fd >= 0) {
      if (::ftruncate(fd, 0) != 0) {
        // nothing more to free
      }
      ::close(fd);
    }
    try {
      bag->close();
    } catch (const std::exception&) {
      (void)bag.release();  // its destructor would throw
      bag = std::make_unique<rosbag::Bag>();
      return;
    }
    if (const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC); fd >= 0) {
      if (::ftruncate(fd, 0) != 0) {
        // an empty file, not half a bag: nothing else to do
      }
      ::close(fd);
    }
  }

  template <typename M>
  std::string write(const std::string& topic, double t, const M& msg) {
    if (!open) return "the bag is not open";
    if (failed) return "the bag could not be written";
    const bool new_topic = std::find(topics.begin(), topics.end(), topic) == topics.end();
    try {
      bag->write(topic, stamp(t), msg);
    } catch (const std::exception& e) {
      failed = true;
      return std::string("writing ") + topic + ": " + e.what();
    }
    if (new_topic) topics.push_back(topic);
    const std::uint64_t now = bag->getSize();
    if (now != flushed) {  // the chunk was full: compressed into the file, a new one starts
      flushed = now;
      pending = pending_messages = 0;
      ++chunks;
    } else {
      pending += ros::serialization::serializationLength(msg) + kRecordHeader + (new_topic ? connectionRecord() : 0);
      ++pending_messages;
    }
    return "";
  }
};

Writer::Writer() : impl_(std::make_unique<Impl>()) {}
Writer::~Writer() { close(); }

std::string Writer::open(const std::string& path, std::uint64_t size_cap) {
  constexpr std::uint64_t kChunk = 1024 * 1024, kSmallestChunk = 64 * 1024;
  const std::uint64_t chunk = size_cap > 0 ? std::clamp(size_cap / 16, kSmallestChunk, kChunk) : kChunk;
  close();
  impl_->path = path;
  impl_->failed = false;
  try {
    impl_->bag->open(path, rosbag::bagmode::Write);
    impl_->bag->setCompression(rosbag::compression::LZ4);
    impl_->bag->setChunkThreshold(static_cast<std::uint32_t>(chunk));
  } catch (const std::exception& e) {
    return e.what();
  }
  impl_->open = true;
  impl_->flushed = impl_->bag->getSize();
  impl_->pending = impl_->pending_messages = impl_->chunks = 0;
  impl_->topics.clear();
  return "";
}

bool Writer::isOpen() const { return impl_->open; }

std::string Writer::image(const std::string& topic, double t, std::uint32_t seq, const std::string& frame_id, int width,
                          int height, int channels, const std::uint8_t* data, std::size_t step) {
  if (width <= 0 || height <= 0 || (channels != 1 && channels != 3) || !data)
    return "writing " + topic + ": not an 8-bit mono or BGR image";
  sensor_msgs::Image m;
  m.header = header(t, seq, frame_id);
  m.width = static_cast<std::uint32_t>(width);
  m.height = static_cast<std::uint32_t>(height);
  m.encoding = channels == 3 ? "bgr8" : "mono8";
  m.is_bigendian = 0;
  m.step = static_cast<std::uint32_t>(width * channels);
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  for (int y = 0; y < height; ++y)
    std::copy_n(data + static_cast<std::size_t>(y) * step, m.step,
                m.data.data() + static_cast<std::size_t>(y) * m.step);
  return impl_->write(topic, t, m);
}

std::string Writer::compressed(const std::string& topic, double t, std::uint32_t seq, const std::string& frame_id,
                               const std::string& format, const std::vector<std::uint8_t>& bytes) {
  sensor_msgs::CompressedImage m;
  m.header = header(t, seq, frame_id);
  m.format = format;
  m.data = bytes;
  return impl_->write(topic, t, m);
}

std::string Writer::joints(const std::string& topic, double t, std::uint32_t seq, const std::vector<std::string>& names,
                           const std::vector<double>& position, const std::vector<double>& velocity) {
  sensor_msgs::JointState m;
  m.header = header(t, seq, "");
  m.name = names;
  m.position = position;
  m.velocity = velocity;
  return impl_->write(topic, t, m);
}

std::string Writer::text(const std::string& topic, double t, const std::string& data) {
  std_msgs::String m;
  m.data = data;
  return impl_->write(topic, t, m);
}

std::uint64_t Writer::size() const { return impl_->open ? impl_->bag->getSize() : 0; }

std::uint64_t Writer::sizeBoundAfter(std::uint64_t payload_bytes, int messages) const {
  const Impl& w = *impl_;
  const auto n = static_cast<std::uint64_t>(std::max(messages, 0));
  // Each new message may open a connection; the chunk may also flush in between, which only
  // replaces a bound by the real (smaller) size.
  const std::uint64_t connections = w.topics.size() + n;
  const std::uint64_t chunk = w.pending + payload_bytes + n * (kRecordHeader + w.connectionRecord());
  const std::uint64_t entries = (w.pending_messages + n) * kIndexEntry + connections * kPerConnectionPerChunk;
  // A flush inside these messages starts one more chunk: its record and index entries are
  // counted once more.
  return w.bag->getSize() + chunkBound(chunk) + kChunkOverhead + 2 * entries + w.closeBound(connections, w.chunks + 2);
}

std::string Writer::close() {
  if (!impl_->open) return "";
  impl_->open = false;
  if (impl_->failed) {
    impl_->abandon();
    return "a write failed: the bag is lost (its file is left empty)";
  }
  try {
    impl_->bag->close();
  } catch (const std::exception& e) {
    impl_->abandon();
    return std::string(e.what()) + ": the bag is lost (its file is left empty)";
  }
  return "";
}

namespace {

void fromHeader(const std_msgs::Header& h, Message& m) {
  m.seq = h.seq;
  m.frame_id = h.frame_id;
}

// One message into out; false for a type this reader does not know.
bool decode(const rosbag::MessageInstance& mi, Message& out) {
  out.topic = mi.getTopic();
  out.type = mi.getDataType();
  out.t = mi.getTime().toSec();
  if (auto im = mi.instantiate<sensor_msgs::Image>()) {
    fromHeader(im->header, out);
    out.width = static_cast<int>(im->width);
    out.height = static_cast<int>(im->height);
    out.encoding = im->encoding;
    out.step = im->step;
    out.data = std::move(im->data);
  } else if (auto ci = mi.instantiate<sensor_msgs::CompressedImage>()) {
    fromHeader(ci->header, out);
    out.format = ci->format;
    out.data = std::move(ci->data);
  } else if (auto js = mi.instantiate<sensor_msgs::JointState>()) {
    fromHeader(js->header, out);
    out.names = js->name;
    out.position = js->position;
    out.velocity = js->velocity;
  } else if (auto s = mi.instantiate<std_msgs::String>()) {
    out.text = s->data;
  } else {
    return false;
  }
  return true;
}

}  // namespace

std::string readAll(const std::string& path, std::vector<Message>& out,
                    const std::function<bool(const std::string& topic)>& want) {
  try {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Read);
    rosbag::View view(bag);
    for (const auto& mi : view) {
      if (want && !want(mi.getTopic())) continue;
      Message m;
      if (!decode(mi, m)) return path + ": topic " + mi.getTopic() + " has type " + mi.getDataType() + ", unknown here";
      out.push_back(std::move(m));
    }
  } catch (const std::exception& e) {
    return path + ": " + e.what();
  }
  return "";
}

}  // namespace saccade::bag
