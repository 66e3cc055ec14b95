// Times writing and reading a 3DGS-sized PLY (N rows of 62 float properties, binary little-endian).
//   bench_ply [N=1000000] [FILE=/tmp/ccgs_bench.ply]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "framework/core/timer.h"
#include "framework/io/ply.h"

int main(int argc, char** argv) {
  using namespace ccgs;
  const std::size_t n = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1000000;
  const std::string path = argc > 2 ? argv[2] : (std::filesystem::temp_directory_path() / "ccgs_bench.ply").string();
  io::PlyElement vertex("vertex", n);
  for (int c = 0; c < 62; ++c) {
    std::vector<float> column(n);
    for (std::size_t i = 0; i < n; ++i) column[i] = static_cast<float>(i % 1000) * 0.001f + static_cast<float>(c);
    std::string name = "p";
    name += std::to_string(c);
    vertex.Add(std::move(name), std::move(column));
  }
  io::PlyData ply;
  ply.elements.push_back(std::move(vertex));
  core::Timer timer;
  io::WritePly(path, ply);
  const double write_s = timer.Seconds();
  timer.Restart();
  const io::PlyData back = io::ReadPly(path);
  const double read_s = timer.Seconds();
  const double mb = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::printf("%zu rows x 62 floats (%.0f MB): write %.3f s, read %.3f s\n", n, mb, write_s, read_s);
  std::filesystem::remove(path);
  return back.Element("vertex").rows() == n ? 0 : 1;
}
