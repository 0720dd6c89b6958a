#pragma once
/// \file camera.hpp
/// A pinhole camera: eye, target, vertical field of view; +y is up.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include <bvh/aabb.hpp>
#include <bvh/ray.hpp>

namespace examples {

/// Primary rays through pixel centres. Computed in double and rounded to the tree's scalar,
/// so a float and a double render see the same rays.
class Camera {
public:
    using Vec = bvh::Vec3<double>;

    /// `fov_degrees` is the vertical opening angle, in (0, 180).
    Camera(const Vec& eye, const Vec& target, double fov_degrees) : eye_(eye), target_(target), fov_(fov_degrees) {
        if (!(fov_degrees > 0 && fov_degrees < 180))
            throw std::invalid_argument("camera field of view must be in (0, 180) degrees");
        if (!bvh::is_finite(eye) || !bvh::is_finite(target) || eye == target)
            throw std::invalid_argument("camera eye and target must be finite and distinct");
        forward_ = glm::normalize(target - eye);
        // Looking straight up or down: any horizontal axis serves as "right".
        Vec up(0, 1, 0);
        if (glm::length(glm::cross(forward_, up)) < 1e-9) up = Vec(0, 0, -1);
        right_ = glm::normalize(glm::cross(forward_, up));
        up_ = glm::cross(right_, forward_);
    }

    /// The default view: seen from the front right and above (a "3/4 view", so a y-up model
    /// shows its front, side and top), at the distance where all eight corners of `box`
    /// fall inside the frame, with a 5 % margin.
    static Camera framing(const bvh::Aabb<double>& box, double aspect, double fov_degrees = 35) {
        if (box.empty()) return Camera(Vec(0, 0, 3), Vec(0, 0, 0), fov_degrees);
        const Vec center = box.center();
        const Vec from = glm::normalize(Vec(0.9, 0.55, 1.4));
        // Any distance gives the basis; only the direction matters.
        const Camera oriented(center + from, center, fov_degrees);
        const double tan_vertical = std::tan(0.5 * fov_degrees * pi / 180) / 1.05;
        const double tan_horizontal = tan_vertical * aspect;
        double distance = 0;
        for (int corner = 0; corner < 8; ++corner) {
            const Vec p(corner & 1 ? box.max.x : box.min.x, corner & 2 ? box.max.y : box.min.y,
                        corner & 4 ? box.max.z : box.min.z);
            const Vec offset = p - center;
            // The corner's depth in front of an eye at `distance` is distance + dot(offset, forward).
            const double towards_eye = -glm::dot(offset, oriented.forward_);
            distance = std::max({distance, towards_eye + std::abs(glm::dot(offset, oriented.right_)) / tan_horizontal,
                                 towards_eye + std::abs(glm::dot(offset, oriented.up_)) / tan_vertical});
        }
        // A flat or point-like box still needs the eye off the target.
        distance = std::max(distance, 1e-3 * std::max(1.0, glm::length(center)));
        return Camera(center + distance * from, center, fov_degrees);
    }

    /// Parses "ex,ey,ez,tx,ty,tz[,fov]" (fov in degrees, default 35).
    static Camera parse(const std::string& text) {
        std::vector<double> values;
        std::stringstream in(text);
        std::string item;
        while (std::getline(in, item, ',')) {
            std::size_t used = 0;
            double value = 0;
            try {
                value = std::stod(item, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos)
                throw std::invalid_argument("--camera: '" + item + "' is not a number");
            values.push_back(value);
        }
        if (values.size() != 6 && values.size() != 7)
            throw std::invalid_argument("--camera expects ex,ey,ez,tx,ty,tz[,fov], got " +
                                        std::to_string(values.size()) + " numbers");
        return Camera(Vec(values[0], values[1], values[2]), Vec(values[3], values[4], values[5]),
                      values.size() == 7 ? values[6] : 35.0);
    }

    /// The ray through the centre of pixel (x, y) of a width x height image; y = 0 is the top row.
    template <class T>
    bvh::Ray<T> ray(std::size_t x, std::size_t y, std::size_t width, std::size_t height) const {
        const double scale = std::tan(0.5 * fov_ * pi / 180);
        const double aspect = double(width) / double(height);
        const double sx = (2 * (double(x) + 0.5) / double(width) - 1) * scale * aspect;
        const double sy = (1 - 2 * (double(y) + 0.5) / double(height)) * scale;
        const Vec direction = glm::normalize(forward_ + sx * right_ + sy * up_);
        return {bvh::Vec3<T>(eye_), bvh::Vec3<T>(direction)};
    }

    const Vec& eye() const { return eye_; }
    const Vec& target() const { return target_; }
    double fov_degrees() const { return fov_; }
    /// "ex,ey,ez,tx,ty,tz,fov", the form --camera accepts.
    std::string to_string() const {
        std::ostringstream out;
        out.precision(6);
        out << eye_.x << ',' << eye_.y << ',' << eye_.z << ',' << target_.x << ',' << target_.y << ','
            << target_.z << ',' << fov_;
        return out.str();
    }

private:
    static constexpr double pi = 3.14159265358979323846;
    Vec eye_, target_;
    double fov_;
    Vec forward_, right_, up_;
};

}  // namespace examples
