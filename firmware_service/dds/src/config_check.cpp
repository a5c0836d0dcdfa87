// Start-up checks of the DDS side that need no participant: names that the
// wire or Cyclone would refuse later, and a Cyclone configuration that
// cannot work with DDS Security. canopyd --check-config runs them too.
#include <fstream>
#include <sstream>

#include "canopy.h"
#include "canopy/dds/publisher.h"

namespace canopy::dds {
namespace {

constexpr size_t kMaxTopicNameChars = 200;  // well under Cyclone's and ROS 2's limits
constexpr size_t kMaxUriFileBytes = 1 << 20;

bool isNameChar(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '/';
}

// A topic (or frame) name as ROS 2 allows it: tokens of [A-Za-z0-9_] that do
// not start with a digit, separated by single '/'. `leadingSlash`: a ROS
// topic may be given absolute.
std::string nameProblem(const std::string& name, bool leadingSlash) {
    if (name.empty()) return "must not be empty";
    if (name.size() > kMaxTopicNameChars) {
        return "longer than " + std::to_string(kMaxTopicNameChars) + " characters";
    }
    const std::string body = leadingSlash && name.front() == '/' ? name.substr(1) : name;
    for (char c : body) {
        if (!isNameChar(c)) return std::string("holds '") + c + "' (allowed: A-Z a-z 0-9 _ /)";
    }
    if (body.empty() || body.front() == '/' || body.back() == '/') {
        return "must not start or end with '/'";
    }
    if (body.find("//") != std::string::npos) return "must not hold '//'";
    for (size_t i = 0; i < body.size(); ++i) {
        const bool tokenStart = i == 0 || body[i - 1] == '/';
        if (tokenStart && body[i] >= '0' && body[i] <= '9') {
            return "a name token must not start with a digit";
        }
    }
    return "";
}

Status checkName(const char* key, const std::string& name, bool leadingSlash, bool optional) {
    if (optional && name.empty()) return {};
    if (std::string why = nameProblem(name, leadingSlash); !why.empty()) {
        return Error{std::string(key) + " '" + name + "': " + why};
    }
    return {};
}

// A TF frame id is not a topic name ('-' and '.' are common in them): any
// visible ASCII, no spaces, not empty.
Status checkFrameId(const std::string& frameId) {
    if (frameId.empty()) return Error{"dds.frame_id: must not be empty"};
    for (char c : frameId) {
        if (c <= ' ' || c > '~') {
            return Error{"dds.frame_id '" + frameId +
                         "': holds a space or a character outside visible ASCII"};
        }
    }
    return {};
}

// The XML of CYCLONEDDS_URI: a comma-separated list of file:// URIs, bare
// paths or inline XML fragments.
Result<std::string> cycloneXml(const std::string& uri) {
    std::string xml;
    std::stringstream parts(uri);
    std::string part;
    while (std::getline(parts, part, ',')) {
        const size_t first = part.find_first_not_of(" \t\n");
        if (first == std::string::npos) continue;
        part = part.substr(first);
        if (part.front() == '<') {
            xml += part;
            continue;
        }
        const std::string path = part.rfind("file://", 0) == 0 ? part.substr(7) : part;
        std::ifstream in(path);
        if (!in) return Error{"CYCLONEDDS_URI names " + path + ", which cannot be read"};
        std::string text(kMaxUriFileBytes, '\0');
        in.read(text.data(), static_cast<std::streamsize>(text.size()));
        text.resize(static_cast<size_t>(in.gcount()));
        xml += text;
    }
    return xml;
}

bool holdsTrueElement(const std::string& xml, const std::string& element) {
    const std::string open = "<" + element + ">";
    for (size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at + 1)) {
        const size_t value = xml.find_first_not_of(" \t\n", at + open.size());
        if (value != std::string::npos && xml.compare(value, 4, "true") == 0) return true;
    }
    return false;
}

}  // namespace

Status validateDdsConfig(const DdsConfig& config) {
    if (config.frameId.size() >= canopy_msg_FRAME_ID_CAPACITY) {
        return Error{"dds.frame_id '" + config.frameId + "': longer than " +
                     std::to_string(canopy_msg_FRAME_ID_CAPACITY - 1) +
                     " characters (the wire's Header.frame_id)"};
    }
    if (Status s = checkFrameId(config.frameId); !s) return s;
    if (Status s = checkName("dds.topic_prefix", config.topicPrefix, false, false); !s) return s;
    if (Status s = checkName("dds.ros_grid_topic", config.rosGridTopic, true, true); !s) return s;
    if (Status s = checkName("dds.ros_obstacle_topic", config.rosObstacleTopic, true, true); !s) {
        return s;
    }
    if (!(config.framePeriodS > 0.0) || !(config.livelinessLeaseS > 0.0)) {
        return Error{"DDS: frame period and liveliness lease must be positive"};
    }
    return {};
}

Status checkCycloneEnvironment(const char* uri) {
    if (uri == nullptr || *uri == '\0') return {};
    auto xml = cycloneXml(uri);
    if (!xml) return xml.error();
    const bool security = xml->find("<Security") != std::string::npos ||
                          xml->find("<DDSSecurity") != std::string::npos;
    if (security && holdsTrueElement(*xml, "EnableTopicDiscoveryEndpoints")) {
        return Error{
            "CYCLONEDDS_URI enables DDS Security together with "
            "Discovery/EnableTopicDiscoveryEndpoints, which Cyclone cannot run (it aborts): "
            "remove EnableTopicDiscoveryEndpoints or the Security section"};
    }
    return {};
}

}  // namespace canopy::dds
