#!/usr/bin/python3
"""Opens a saccade recording with Debian's python3-rosbag, an independent reader (genpy builds
the message classes from the definitions in the connection headers), and checks what
docs/recording.md promises: the topics and types with ROS's md5sums, lz4 chunks, every message
stamped with its bag time, images that are what they say, events and metadata as JSON."""
import json
import sys

try:
    import rosbag
except ImportError as e:  # a missing reader fails the test, it does not pass it
    sys.exit("read_bag.py: cannot import rosbag (apt-get install python3-rosbag; tools/setup does): %s" % e)

# ROS's own md5sums of the standard types (their .msg definitions).
MD5 = {
    "sensor_msgs/Image": "060021388200f6f0f447d0fcd9c64743",
    "sensor_msgs/CompressedImage": "8f7a12909da2c9d3332d540a0977563f",
    "sensor_msgs/JointState": "3066dcd76a6cfaef579bd0f34173e9fd",
    "std_msgs/String": "992ce8a1687cec8c8bd883ec73ca41d1",
}
TOPICS = {
    "/wide/left/image_raw": "sensor_msgs/Image",
    "/wide/right/image_raw": "sensor_msgs/Image",
    "/wide/joint_states": "sensor_msgs/JointState",
    "/tele/image_raw": "sensor_msgs/Image",
    "/tele/joint_states": "sensor_msgs/JointState",
    "/ptu/joint_states": "sensor_msgs/JointState",
    "/ptu/command": "sensor_msgs/JointState",
    "/ptu/arrived": "sensor_msgs/JointState",
    "/saccade/events": "std_msgs/String",
    "/saccade/config": "std_msgs/String",
    "/saccade/metadata": "std_msgs/String",
    "/saccade/sample": "sensor_msgs/CompressedImage",
}


def fail(msg):
    sys.exit("read_bag.py: " + msg)


def main(path):
    bag = rosbag.Bag(path)
    info = bag.get_type_and_topic_info()
    for t, ty in TOPICS.items():
        if t not in info.topics:
            fail("no topic %s (has %s)" % (t, sorted(info.topics)))
        if info.topics[t].msg_type != ty:
            fail("%s is %s, not %s" % (t, info.topics[t].msg_type, ty))
    for ty, md5 in info.msg_types.items():
        if MD5.get(ty) != md5:
            fail("%s has md5sum %s, ROS's is %s" % (ty, md5, MD5.get(ty)))
    if bag.get_compression_info().compression != "lz4":
        fail("chunks are %s, not lz4" % bag.get_compression_info().compression)
    counts, events, meta, last = {}, [], None, None
    for topic, msg, t in bag.read_messages():
        counts[topic] = counts.get(topic, 0) + 1
        if last is not None and t < last:
            fail("messages out of time order")
        last = t
        if hasattr(msg, "header") and msg.header.stamp != t:
            fail("%s: header.stamp %s is not the bag time %s" % (topic, msg.header.stamp, t))
        if topic.endswith("image_raw"):
            if msg.encoding != "bgr8" or len(msg.data) != msg.height * msg.step or msg.step != msg.width * 3:
                fail("%s: a %dx%d %s image with %d bytes" % (topic, msg.width, msg.height, msg.encoding, len(msg.data)))
        elif topic == "/saccade/events":
            events.append(json.loads(msg.data))
        elif topic == "/saccade/metadata":
            meta = json.loads(msg.data)
        elif topic == "/saccade/sample" and msg.format not in ("png", "jpeg"):
            fail("the sample's format is %s" % msg.format)
    kinds = [e.get("event") for e in events]
    for k in ("search", "fixation", "done"):
        if k not in kinds:
            fail("no %s event among %s" % (k, sorted(set(kinds))))
    if meta is None or "geometry" not in meta or meta["request"]["count"] < 1:
        fail("metadata without the request or geometry: %s" % meta)
    if counts["/wide/left/image_raw"] != counts["/wide/right/image_raw"]:
        fail("unpaired wide images: %s" % counts)
    fixations = kinds.count("fixation")
    if counts["/ptu/command"] < fixations or counts["/tele/image_raw"] < fixations:
        fail("%d fixations but %d moves and %d telephoto frames" % (fixations, counts["/ptu/command"],
                                                                    counts["/tele/image_raw"]))
    print("read_bag.py: %s: %d messages, %d fixations, %s" % (path, sum(counts.values()), fixations,
                                                              ", ".join("%s %d" % kv for kv in sorted(counts.items()))))


if __name__ == "__main__":
    main(sys.argv[1])
