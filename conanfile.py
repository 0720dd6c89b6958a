"""Conan 2 recipe: the installed CMake package of this source tree, header-only.

    conan create . --build=missing     # packages bvh/<version> and runs test_package/

Not run in CI here: Conan comes from PyPI, which our machines cannot reach (docs/packaging.md).
"""
import os
import re

from conan import ConanFile
from conan.tools.build import check_min_cppstd
from conan.tools.cmake import CMake, CMakeDeps, CMakeToolchain, cmake_layout
from conan.tools.files import copy, load, rmdir


class BvhConan(ConanFile):
    name = "bvh"
    description = "Header-only C++17 bounding volume hierarchy: ray and region queries over triangles or any primitive"
    license = "MIT"
    topics = ("bvh", "ray-tracing", "spatial-index", "header-only")
    package_type = "header-library"
    # Settings configure the CMake install (and check C++17); package_id() clears them, so
    # one package serves every configuration.
    settings = "os", "arch", "compiler", "build_type"
    exports_sources = "CMakeLists.txt", "cmake/*", "include/*", "LICENSE"
    no_copy_source = True

    def set_version(self):
        # One source of truth: the version header, which CMake checks against project().
        header = load(self, os.path.join(self.recipe_folder, "include", "bvh", "version.hpp"))
        self.version = re.search(r'#define BVH_VERSION_STRING "([^"]+)"', header).group(1)

    def layout(self):
        cmake_layout(self)

    def requirements(self):
        # The GLM the test suite runs against (Debian's libglm-dev is 0.9.9.8).
        self.requires("glm/0.9.9.8")

    def package_id(self):
        self.info.clear()

    def validate(self):
        check_min_cppstd(self, 17)

    def generate(self):
        toolchain = CMakeToolchain(self)
        toolchain.cache_variables["BVH_INSTALL"] = "ON"
        toolchain.cache_variables["BVH_BUILD_TESTS"] = "OFF"
        toolchain.cache_variables["BVH_BUILD_BENCH"] = "OFF"
        toolchain.cache_variables["BVH_BUILD_EXAMPLES"] = "OFF"
        toolchain.generate()
        CMakeDeps(self).generate()

    def build(self):
        cmake = CMake(self)
        cmake.configure()  # nothing to compile; configure checks the version and writes bvh.pc

    def package(self):
        CMake(self).install()
        copy(self, "LICENSE", self.source_folder, os.path.join(self.package_folder, "licenses"))
        # CMakeDeps and PkgConfigDeps write consumers' files from package_info(); Conan
        # packages do not ship their own (and the licence is in licenses/).
        rmdir(self, os.path.join(self.package_folder, "share"))

    def package_info(self):
        self.cpp_info.set_property("cmake_file_name", "bvh")
        self.cpp_info.set_property("cmake_target_name", "bvh::bvh")
        self.cpp_info.set_property("pkg_config_name", "bvh")
        self.cpp_info.bindirs = []
        self.cpp_info.libdirs = []
        if self.settings.os in ["Linux", "FreeBSD"]:
            self.cpp_info.system_libs = ["pthread"]  # the parallel build runs std::thread
