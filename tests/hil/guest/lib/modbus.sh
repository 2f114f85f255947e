# Sourced by guest tests: the PLC's side over Modbus TCP on the guest's loopback, with mbpoll
# (PDU addresses, -0), on port $mb_port (1502 unless set before sourcing).
mb_port=${mb_port:-1502}
# mb -r ADDR -c COUNT: "ADDR=VALUE ..." for the words read (signed 16-bit, as mbpoll prints them).
mb() { mbpoll -m tcp -p "$mb_port" -0 -1 "$@" 127.0.0.1 | sed -n 's/^\[\([0-9]*\)\]:[[:space:]]*\([-0-9]*\).*/\1=\2/p' | tr '\n' ' '; }
# mb_u32 ADDR: the 32-bit value at ADDR, ADDR+1 (word order ABCD, the default).
mb_u32() { mb -r "$1" -c 2 | awk -F'[= ]' '{ hi = $2; lo = $4; if (hi < 0) hi += 65536; if (lo < 0) lo += 65536; print hi * 65536 + lo }'; }
mb_write() { mbpoll -m tcp -p "$mb_port" -0 -1 -r 0 127.0.0.1 "$1" > /dev/null; }
# The PLC's acknowledge: RESULT_ACK up (with TRIGGER_ENABLE), then down again for the next one.
ack() { mb_write 5; mb_write 1; }
