// ROS 1 bag files (format 2.0, lz4-compressed chunks) through Debian's librosbag-storage, with the
// standard message types sensor_msgs/Image, sensor_msgs/CompressedImage, sensor_msgs/JointState
// and std_msgs/String (their generated classes, so the md5sums and message definitions in the
// connection headers are ROS's own). The only file that sees ROS headers is bag_io.cpp, built as
// C++17 (the generated message headers do not compile as C++20); this header uses std types only.
// Nothing here throws: every failure comes back as a message. Thread-bound.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace saccade::bag {

class Writer {
 public:
  Writer();
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Creates (truncates) path; "" or what failed. size_cap (0: none) is the size the caller will
  // hold the bag to with sizeBoundAfter: chunks are then at most a 16th of it (1 MiB at most,
  // 64 KiB at least), so that what a bound cannot know before a chunk is compressed stays small.
  std::string open(const std::string& path, std::uint64_t size_cap = 0);
  bool isOpen() const;
  // t: seconds of the message's (world) time; it becomes both the bag time and header.stamp.
  // Images: 8-bit, channels 1 (mono8) or 3 (bgr8), rows of step bytes.
  std::string image(const std::string& topic, double t, std::uint32_t seq, const std::string& frame_id, int width,
                    int height, int channels, const std::uint8_t* data, std::size_t step);
  std::string compressed(const std::string& topic, double t, std::uint32_t seq, const std::string& frame_id,
                         const std::string& format, const std::vector<std::uint8_t>& bytes);
  std::string joints(const std::string& topic, double t, std::uint32_t seq, const std::vector<std::string>& names,
                     const std::vector<double>& position, const std::vector<double>& velocity = {});
  std::string text(const std::string& topic, double t, const std::string& data);
  std::uint64_t size() const;  // bytes written so far (chunks flushed to the file)
  // An upper bound of the file's size once it is closed, were messages of payload_bytes in all
  // (their data fields) written next: what is on disk, the open chunk and these messages
  // uncompressed at LZ4's worst case, their records, index entries and one connection record
  // each, and the index close() writes. A size cap that checks it before a write holds exactly.
  std::uint64_t sizeBoundAfter(std::uint64_t payload_bytes, int messages) const;
  // "" or why the bag could not be finished; after a failed write (a full disk) the file is cut
  // to nothing, which gives the space back, and the error says the bag is lost.
  std::string close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One message as read back (the fields of its type; the others stay empty).
struct Message {
  std::string topic, type;
  double t = 0;  // bag time, seconds
  std::uint32_t seq = 0;
  std::string frame_id;
  // sensor_msgs/Image and CompressedImage
  int width = 0, height = 0;
  std::string encoding, format;
  std::vector<std::uint8_t> data;
  std::size_t step = 0;
  // sensor_msgs/JointState
  std::vector<std::string> names;
  std::vector<double> position, velocity;
  // std_msgs/String
  std::string text;
};

// Every message of the bag in time order (only the topics want() accepts, when given); "" or what
// failed (not a bag, a type this reader does not know on a wanted topic, a truncated file).
std::string readAll(const std::string& path, std::vector<Message>& out,
                    const std::function<bool(const std::string& topic)>& want = {});

}  // namespace saccade::bag
