#pragma once
// Modbus TCP framing by the MBAP header: its length field says where a request ends, so the
// server reads a request whole, under one deadline, before anything parses its body.
#include <cstdint>
#include <span>

namespace dfgap::plc {

inline constexpr int kMbapHeaderBytes = 7;  // transaction id, protocol id, length, unit id

// The PDU bytes that follow the header, from its length field; -1: not a Modbus TCP request
// (a protocol id other than 0, or a length outside 2..254, which no 260-byte ADU fits).
int mbap_pdu_length(std::span<const uint8_t, kMbapHeaderBytes> header);

// Whether a PDU holds all that its function code says it carries. A longer one is answered and
// its tail ignored; a function whose length is not known from its code needs only the code. A
// function code of 128..255 (an exception reply's) is never a complete request.
bool pdu_complete(std::span<const uint8_t> pdu);

}  // namespace dfgap::plc
