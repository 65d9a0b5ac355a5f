#include "core/binary_io.h"

#include "radray/error.h"

namespace radray {

void BinaryWriter::bytes(const void* data, size_t size) {
  if (mString)
    mString->append(static_cast<const char*>(data), size);
  else
    mStream->write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}

BinaryReader::BinaryReader(std::string_view bytes, std::string corruptMessage)
    : mBytes(bytes), mSize(bytes.size()), mMessage(std::move(corruptMessage)) {}

BinaryReader::BinaryReader(std::istream& in, std::string corruptMessage)
    : mStream(&in), mMessage(std::move(corruptMessage)) {
  const std::istream::pos_type start = in.tellg();
  in.seekg(0, std::ios::end);
  const std::istream::pos_type end = in.tellg();
  in.seekg(start);
  // A stream that cannot tell its size (not a file) has nothing to read.
  mSize = in && start >= 0 && end >= start ? static_cast<uint64_t>(end - start) : 0;
}

bool BinaryReader::tryBytes(void* data, size_t size) {
  if (size > remaining()) return false;
  if (mStream) {
    mStream->read(static_cast<char*>(data), static_cast<std::streamsize>(size));
    if (!*mStream) corrupt();
  } else if (size) {
    std::memcpy(data, mBytes.data() + mAt, size);
  }
  mAt += size;
  return true;
}

const char* BinaryReader::take(size_t size) {
  if (mStream) throw Error("BinaryReader::view reads bytes in memory only (internal)");
  if (size > remaining()) corrupt();
  const char* p = mBytes.data() + mAt;
  mAt += size;
  return p;
}

void BinaryReader::corrupt() const { throw Error(mMessage); }

}  // namespace radray
