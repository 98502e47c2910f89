// Transport: out-of-line destructor (the vtable's home).
#include "device/transport.h"

namespace delta::device {

Transport::~Transport() = default;

} // namespace delta::device
