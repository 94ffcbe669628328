// Meshes are read by assimp in a child process (engine/geometry/mesh_import.hpp): what the child
// sends back is what assimp reads in process, and a child that loops, crashes, floods its output
// or answers garbage costs an error message naming the problem, within the time limit.
#include "engine/geometry/mesh_import.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "engine/geometry/shape.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

std::string mesh_path(const std::string& name) { return std::string(GRASPD_TEST_DATA_DIR) + "/meshes/" + name; }

/// A folder of its own per test, removed after it.
class MeshImport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("graspd_mesh_import_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    ::unsetenv("GRASPD_MESH_IMPORTER");
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// Makes GRASPD_MESH_IMPORTER a shell script with `body` in place of graspd-mesh-import.
  void use_importer_script(const std::string& body) {
    const fs::path script = dir_ / "importer.sh";
    std::ofstream(script) << "#!/bin/sh\n" << body << "\n";
    fs::permissions(script, fs::perms::owner_all);
    ::setenv("GRASPD_MESH_IMPORTER", script.c_str(), 1);
  }
  std::string write_file(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  fs::path dir_;
};

std::string import_error(const std::string& path, const MeshImportLimits& limits = {}) {
  try {
    import_mesh(path, limits);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no exception";
}

TEST_F(MeshImport, TheChildSendsWhatAssimpReadsInProcess) {
  for (const char* name : {"cube.obj", "tetra.stl", "octahedron.ply", "box.gltf", "torus.obj"}) {
    const MeshTriangles in_process = read_mesh_with_assimp(mesh_path(name));
    const MeshTriangles child = import_mesh(mesh_path(name), {});
    ASSERT_FALSE(child.triangles.empty()) << name;
    ASSERT_EQ(child.vertices.size(), in_process.vertices.size()) << name;
    ASSERT_EQ(child.triangles.size(), in_process.triangles.size()) << name;
    for (std::size_t i = 0; i < child.vertices.size(); ++i) EXPECT_EQ(child.vertices[i], in_process.vertices[i]) << name;
    for (std::size_t i = 0; i < child.triangles.size(); ++i) EXPECT_EQ(child.triangles[i], in_process.triangles[i]) << name;
  }
}

TEST_F(MeshImport, AssimpsOwnErrorComesBackWithTheFileNamed) {
  const std::string garbage = mesh_path("garbage.stl");
  EXPECT_NE(import_error(garbage).find("cannot read the mesh"), std::string::npos) << import_error(garbage);
  try {
    load_mesh(garbage);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(garbage + ": ", 0), 0u) << e.what();
  }
}

// The fuzzer's PLY header (tests/fuzz/mesh/regression-assimp-ply-hang.seed): Debian's assimp
// 5.2.5 loops on it for ever, in a file or in memory, calling no progress handler.
TEST_F(MeshImport, AFileOnWhichAssimpLoopsIsStoppedAtTheTimeLimit) {
  std::ifstream seed(std::string(GRASPD_SOURCE_DIR) + "/tests/fuzz/mesh/regression-assimp-ply-hang.seed", std::ios::binary);
  ASSERT_TRUE(seed) << "the fuzz regression input is missing";
  std::string bytes((std::istreambuf_iterator<char>(seed)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.at(0) % 6, 2) << "the seed's first byte picks .ply";
  const std::string ply = write_file("hang.ply", bytes.substr(1));
  MeshImportLimits limits;
  limits.max_seconds = 1.0;
  const auto start = std::chrono::steady_clock::now();
  const std::string error = import_error(ply, limits);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(error.find("did not finish reading the file within 1 s"), std::string::npos) << error;
  EXPECT_GE(elapsed_s, 1.0);
  EXPECT_LT(elapsed_s, 30.0) << "the importer was not stopped";
}

TEST_F(MeshImport, AnImporterThatHangsWithoutOutputIsKilled) {
  use_importer_script("exec sleep 300");
  MeshImportLimits limits;
  limits.max_seconds = 0.5;
  EXPECT_NE(import_error(mesh_path("cube.obj"), limits).find("did not finish"), std::string::npos);
}

TEST_F(MeshImport, AnImporterThatCrashesIsNamedWithItsSignal) {
  use_importer_script("kill -SEGV $$");
  const std::string error = import_error(mesh_path("cube.obj"));
  EXPECT_NE(error.find("crashed"), std::string::npos) << error;
  EXPECT_NE(error.find("signal 11"), std::string::npos) << error;
}

TEST_F(MeshImport, AnImporterThatFailsWithoutAReplyGivesItsExitStatus) {
  use_importer_script("exit 7");
  EXPECT_NE(import_error(mesh_path("cube.obj")).find("exit status 7"), std::string::npos);
}

TEST_F(MeshImport, AReplyOverTheLimitIsRefusedAndTheImporterStopped) {
  use_importer_script("exec yes 0123456789abcdef");
  MeshImportLimits limits;
  limits.max_reply_bytes = 1 << 20;
  const std::string error = import_error(mesh_path("cube.obj"), limits);
  EXPECT_NE(error.find("more triangles than the import limit of 1 MiB"), std::string::npos) << error;
}

TEST_F(MeshImport, AGarbledReplyIsRefused) {
  use_importer_script("echo hello");
  EXPECT_NE(import_error(mesh_path("cube.obj")).find("reply is malformed"), std::string::npos);
}

TEST_F(MeshImport, AMissingOrNonExecutableImporterIsNamed) {
  const std::string not_executable = write_file("plain.txt", "text");
  ::setenv("GRASPD_MESH_IMPORTER", not_executable.c_str(), 1);
  const std::string error = import_error(mesh_path("cube.obj"));
  EXPECT_NE(error.find("GRASPD_MESH_IMPORTER=" + not_executable + " is not an executable file"), std::string::npos) << error;
}

TEST_F(MeshImport, ATimeLimitThatIsNotPositiveIsRefused) {
  MeshImportLimits limits;
  limits.max_seconds = 0.0;
  EXPECT_NE(import_error(mesh_path("cube.obj"), limits).find("time limit must be a positive"), std::string::npos);
}

TEST(MeshReply, RoundTripsAndRefusesWhatDoesNotFit) {
  MeshTriangles mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5}};
  mesh.triangles = {{0, 1, 2}};
  const std::string reply = encode_mesh_reply(mesh);
  const MeshTriangles back = decode_mesh_reply(reply);
  ASSERT_EQ(back.vertices.size(), 3u);
  EXPECT_EQ(back.vertices[2], mesh.vertices[2]);
  EXPECT_EQ(back.triangles.at(0), mesh.triangles[0]);

  const auto error_of = [](const std::string& bytes) {
    try {
      decode_mesh_reply(bytes);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(error_of(reply.substr(0, reply.size() - 1)).find("malformed"), std::string::npos);
  EXPECT_NE(error_of(reply + "x").find("malformed"), std::string::npos);
  EXPECT_NE(error_of("").find("malformed"), std::string::npos);
  mesh.triangles = {{0, 1, 3}};
  EXPECT_NE(error_of(encode_mesh_reply(mesh)).find("refers to vertex 3"), std::string::npos);
  EXPECT_EQ(error_of(encode_mesh_error("assimp says no")), "assimp says no");
}

}  // namespace
}  // namespace graspd::engine
