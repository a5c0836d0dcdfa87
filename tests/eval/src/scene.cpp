// scene.json and poses.txt readers (scene.h).
#include "canopy/eval/scene.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace canopy::eval {

namespace {

using Json = nlohmann::json;

// "<file>: <where>: <what>" for a JSON field.
Error fieldError(const std::filesystem::path& path, const std::string& where,
                 const std::string& what) {
    return Error{path.string() + ": " + where + ": " + what};
}

// Reads object[key] as a finite number into value; `required` false keeps
// value when the key is absent.
Status readNumber(const std::filesystem::path& path, const Json& object, const std::string& where,
                  const char* key, double& value, bool required = true) {
    const auto it = object.find(key);
    const std::string field = where + "." + key;
    if (it == object.end()) {
        if (!required) return Status::success();
        return fieldError(path, field, "missing");
    }
    if (!it->is_number()) return fieldError(path, field, "not a number");
    value = it->get<double>();
    if (!std::isfinite(value)) return fieldError(path, field, "not finite");
    return Status::success();
}

Status requirePositive(const std::filesystem::path& path, const std::string& field, double value) {
    if (value > 0.0) return Status::success();
    return fieldError(path, field, "must be > 0 (is " + std::to_string(value) + ")");
}

Result<SceneTrunk> readTrunk(const std::filesystem::path& path, const Json& item,
                             const std::string& where) {
    if (!item.is_object()) return fieldError(path, where, "not an object");
    SceneTrunk trunk;
    for (auto [key, value] :
         {std::pair{"x", &trunk.xM}, std::pair{"y", &trunk.yM},
          std::pair{"diameter_m", &trunk.diameterM}, std::pair{"height_m", &trunk.heightM},
          std::pair{"tilt_deg", &trunk.tiltDeg}, std::pair{"tilt_dir_deg", &trunk.tiltDirDeg}}) {
        if (auto status = readNumber(path, item, where, key, *value); !status)
            return status.error();
    }
    if (auto status = readNumber(path, item, where, "z", trunk.baseZM, false); !status)
        return status.error();
    if (auto status = requirePositive(path, where + ".diameter_m", trunk.diameterM); !status)
        return status.error();
    if (auto status = requirePositive(path, where + ".height_m", trunk.heightM); !status)
        return status.error();
    return trunk;
}

Result<SceneObstacle> readObstacle(const std::filesystem::path& path, const Json& item,
                                   const std::string& where) {
    if (!item.is_object()) return fieldError(path, where, "not an object");
    SceneObstacle obstacle;
    const auto kind = item.find("kind");
    if (kind == item.end()) return fieldError(path, where + ".kind", "missing");
    if (!kind->is_string()) return fieldError(path, where + ".kind", "not a string");
    obstacle.kind = kind->get<std::string>();
    for (auto [key, value] :
         {std::pair{"x", &obstacle.xM}, std::pair{"y", &obstacle.yM}, std::pair{"z", &obstacle.zM},
          std::pair{"size_x_m", &obstacle.sizeXM}, std::pair{"size_y_m", &obstacle.sizeYM},
          std::pair{"size_z_m", &obstacle.sizeZM}, std::pair{"yaw_deg", &obstacle.yawDeg}}) {
        if (auto status = readNumber(path, item, where, key, *value); !status)
            return status.error();
    }
    for (auto [key, value] :
         {std::pair{"size_x_m", obstacle.sizeXM}, std::pair{"size_y_m", obstacle.sizeYM},
          std::pair{"size_z_m", obstacle.sizeZM}}) {
        if (auto status = requirePositive(path, where + "." + key, value); !status)
            return status.error();
    }
    return obstacle;
}

// The array under `key`, or an error naming it.
Result<const Json*> arrayField(const std::filesystem::path& path, const Json& json,
                               const char* key) {
    const auto it = json.find(key);
    if (it == json.end()) return fieldError(path, key, "missing");
    if (!it->is_array()) return fieldError(path, key, "not an array");
    return &*it;
}

}  // namespace

bool SceneObstacle::isNegative() const {
    for (const char* negative : kNegativeKinds) {
        if (kind == negative) return true;
    }
    return false;
}

Result<Scene> readScene(const std::filesystem::path& path) {
    std::ifstream file(path);
    if (!file) return Error{path.string() + ": cannot open"};
    Json json = Json::parse(file, nullptr, false);
    if (json.is_discarded()) return Error{path.string() + ": not valid JSON"};
    if (!json.is_object()) return Error{path.string() + ": not a JSON object"};
    const auto format = json.find("format");
    if (format == json.end() || !format->is_string() || *format != kSceneFormat)
        return fieldError(path, "format", std::string("missing or not \"") + kSceneFormat + "\"");
    Scene scene;
    auto trunks = arrayField(path, json, "trunks");
    if (!trunks) return trunks.error();
    for (size_t i = 0; i < trunks.value()->size(); ++i) {
        auto trunk = readTrunk(path, (*trunks.value())[i], "trunks[" + std::to_string(i) + "]");
        if (!trunk) return trunk.error();
        scene.trunks.push_back(trunk.value());
    }
    auto obstacles = arrayField(path, json, "obstacles");
    if (!obstacles) return obstacles.error();
    for (size_t i = 0; i < obstacles.value()->size(); ++i) {
        auto obstacle =
            readObstacle(path, (*obstacles.value())[i], "obstacles[" + std::to_string(i) + "]");
        if (!obstacle) return obstacle.error();
        scene.obstacles.push_back(obstacle.value());
    }
    return scene;
}

cv::Matx33d rotationOfQuaternion(double qx, double qy, double qz, double qw) {
    const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
    const double x = qx / norm;
    const double y = qy / norm;
    const double z = qz / norm;
    const double w = qw / norm;
    return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
            2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

Result<std::vector<CameraPose>> readPoses(const std::filesystem::path& path, int frameCount) {
    std::ifstream file(path);
    if (!file) return Error{path.string() + ": cannot open"};
    std::vector<CameraPose> poses;
    std::string line;
    for (int lineNumber = 1; std::getline(file, line); ++lineNumber) {
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        const std::string where = path.string() + ":" + std::to_string(lineNumber) + ": ";
        std::istringstream fields(line);
        long frame = -1;
        double v[7] = {};
        std::string extra;
        if (!(fields >> frame >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6]) ||
            (fields >> extra)) {
            return Error{where + "expected \"<frame> x y z qx qy qz qw\", got \"" + line + "\""};
        }
        if (frame != static_cast<long>(poses.size()))
            return Error{where + "frame " + std::to_string(frame) + ", expected " +
                         std::to_string(poses.size()) + " (frames in order from 0)"};
        for (double value : v) {
            if (!std::isfinite(value)) return Error{where + "value not finite"};
        }
        const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
        if (std::abs(norm - 1.0) > kQuaternionNormTolerance)
            return Error{where + "quaternion norm " + std::to_string(norm) + ", expected 1"};
        poses.push_back({rotationOfQuaternion(v[3], v[4], v[5], v[6]), {v[0], v[1], v[2]}});
    }
    if (static_cast<int>(poses.size()) != frameCount)
        return Error{path.string() + ": holds " + std::to_string(poses.size()) +
                     " poses, sequence.yaml has frame_count " + std::to_string(frameCount)};
    return poses;
}

}  // namespace canopy::eval
