// The MCAP reader, strict and recovering (io/mcap.h), on any bytes: each
// either reads the file or throws selene::Error. Checked beside that:
// - what the strict reader accepts is a closed file, and the recovering
//   reader reads it the same (same channels, same messages);
// - every message names a channel the file declared;
// - the recovering reader on a cut of a file (as a killed writer leaves
//   one) reads a prefix of the whole file's messages, never a message the
//   whole file does not have, and says it was not closed.
// The cut is at a fraction of the input given by its last byte.
#include <string>

#include "fuzz_support.h"
#include "selene/io/mcap.h"

namespace {

using selene::io::McapContents;
using selene::io::McapMessage;

bool Same(const McapMessage& a, const McapMessage& b) {
  return a.channel_id == b.channel_id && a.sequence == b.sequence && a.log_time_ns == b.log_time_ns &&
         a.publish_time_ns == b.publish_time_ns && a.data == b.data;
}

void CheckChannels(const McapContents& c) {
  for (const McapMessage& m : c.messages)
    if (!c.channels.count(m.channel_id)) selene::fuzz::Finding("a message on a channel the file never declared");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static selene::fuzz::TempFile whole("mcap_fuzz.mcap"), cut("mcap_fuzz_cut.mcap");
  const auto& path = whole.Write(data, size);
  McapContents strict, recovered;
  bool strict_ok = false, recovered_ok = false;
  try {
    strict = selene::io::ReadMcap(path);
    strict_ok = true;
  } catch (const selene::Error&) {
  }
  try {
    recovered = selene::io::ReadMcap(path, true);
    recovered_ok = true;
  } catch (const selene::Error&) {
  }
  if (strict_ok) {
    if (!strict.closed) selene::fuzz::Finding("the strict reader returned a file it says was not closed");
    CheckChannels(strict);
    if (!recovered_ok) selene::fuzz::Finding("the recovering reader refused a file the strict reader read");
    if (!recovered.closed || recovered.truncated) selene::fuzz::Finding("a closed file read as unclosed in recovery");
    if (recovered.messages.size() != strict.messages.size() || recovered.channels.size() != strict.channels.size())
      selene::fuzz::Finding("strict and recovering readers disagree on a closed file");
    for (size_t i = 0; i < strict.messages.size(); ++i)
      if (!Same(strict.messages[i], recovered.messages[i])) selene::fuzz::Finding("a message read differently");
  }
  if (recovered_ok) {
    CheckChannels(recovered);
    if (recovered.truncated && recovered.truncated_at > size) selene::fuzz::Finding("truncated past the file's end");
  }
  // a killed writer's file: the whole file cut short
  if (strict_ok && size > 1) {
    const size_t n = size * data[size - 1] / 256;
    if (n < size) {
      const auto& cut_path = cut.Write(data, n);
      try {
        const McapContents c = selene::io::ReadMcap(cut_path, true);
        if (c.closed) selene::fuzz::Finding("a file cut short read as closed");
        if (c.messages.size() > strict.messages.size()) selene::fuzz::Finding("a cut file has more messages");
        for (size_t i = 0; i < c.messages.size(); ++i)
          if (!Same(c.messages[i], strict.messages[i])) selene::fuzz::Finding("a cut file's message is not the whole file's");
      } catch (const selene::Error&) {
        // a cut inside the header: nothing to recover
      }
    }
  }
  return 0;
}
