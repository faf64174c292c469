// rotclean_gen: writes a synthetic motion-capture .glb of any size (see gen_clip.hpp), or, with
// --roundtrip IN OUT, loads IN through the library and writes it unchanged to OUT (the baseline
// that tools/bench/peers.sh times: the library's own load + save).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <system_error>

#include "gen_clip.hpp"
#include "heap_tuning.hpp"
#include "rotclean/gltf_io.hpp"

namespace {

// Writes through a temporary beside `out` and renames it, so a failure leaves nothing at `out`.
void write_file(const std::filesystem::path& out, const std::vector<std::uint8_t>& bytes) {
  std::filesystem::path tmp = out;
  tmp += ".rotclean_gen.tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    f.close();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error(out.string() + ": cannot write the file");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, out, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(out.string() + ": cannot write the file (" + ec.message() + ")");
  }
}

}  // namespace

int main(int argc, char** argv) {
  rotclean::cli::tune_heap();
  CLI::App app{"rotclean_gen: write a synthetic motion-capture clip as .glb"};
  rotclean::gen::GenOptions o;
  std::string out;
  std::vector<std::string> roundtrip;
  app.add_option("--joints", o.joints, "joints in the skeleton (a binary tree)")
      ->capture_default_str();
  app.add_option("--rate", o.rate_hz, "keys per second")->capture_default_str();
  app.add_option("--seconds", o.seconds, "clip duration")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed (same seed, same bytes)")->capture_default_str();
  app.add_option("--flip-every", o.flip_every, "negate one key in this many (0: none)")
      ->capture_default_str();
  app.add_option("--noise", o.noise_rad, "per-key noise, radians")->capture_default_str();
  bool no_skin = false;
  app.add_flag("--no-skin", no_skin, "write no skin (nodes only)");
  app.add_option("-o,--output", out, "the .glb to write");
  app.add_option("--roundtrip", roundtrip, "IN OUT: load IN with rotclean and write it to OUT")
      ->expected(2);
  CLI11_PARSE(app, argc, argv);
  try {
    if (!roundtrip.empty()) {
      rotclean::write(rotclean::load(roundtrip[0]), roundtrip[1]);
      return 0;
    }
    if (out.empty()) throw std::invalid_argument("give the output file with -o FILE.glb");
    o.skin = !no_skin;
    const rotclean::gen::GenClip clip = rotclean::gen::generate_clip(o);
    write_file(out, rotclean::gen::clip_to_glb(clip));
    std::cout << out << ": " << clip.joints.size() << " joints, "
              << rotclean::gen::rotation_key_count(clip) << " rotation keys\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rotclean_gen: " << e.what() << "\n";
    return 1;
  }
}
