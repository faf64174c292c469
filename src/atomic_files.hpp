// Files written atomically, as a set: each is written to a hidden temporary file beside its
// destination (same folder, so the rename cannot cross file systems), fsynced, and renamed into
// place only when every file of the set is written; a set not committed leaves nothing behind.
// Failures throw OutputError naming `out_name`, the file and the system's reason.
#pragma once
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace rotclean::detail {

struct Transaction {
  struct Entry {
    std::filesystem::path temp, final;
  };
  std::vector<Entry> entries;
  std::string out_name;  // the output the user asked for, for messages
  bool done = false;

  Transaction() = default;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();  // removes the temporary files unless committed

  // The file `final` made of `bytes`, or of `pieces` one after the other.
  void add(const std::filesystem::path& final, std::span<const std::uint8_t> bytes);
  void add(const std::filesystem::path& final,
           std::span<const std::span<const std::uint8_t>> pieces);

  // Renames every temporary file into place; the last one added (the .gltf or .glb that
  // references the others) is renamed last. Several files cannot be replaced in one step, so an
  // existing main file is first moved aside (to a hidden name beside it, removed at the end): a
  // kill between the renames then leaves no main file rather than an old .gltf reading a new
  // .bin, and the old file survives under the hidden name.
  void commit();

 private:
  [[noreturn]] void fail(const std::filesystem::path& p, const std::string& what, int err);
  // A new, empty hidden file beside `final` (".NAME<tag>XXXXXX"), open; its path in `made`.
  int create_beside(const std::filesystem::path& final, const char* tag,
                    std::filesystem::path& made);
};

}  // namespace rotclean::detail
