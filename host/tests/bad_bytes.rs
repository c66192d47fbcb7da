//! Bad bytes on the bus never panic the host: a status frame whose length field is too short
//! to hold its own header (which makes dynamixel2 0.9.1 compute `length - 2` on a value below
//! 2) comes back as an error, in debug builds too (the workspace turns off overflow checks
//! for dynamixel2 alone, so the subtraction wraps into its buffer-size check instead).

use armature::bus::{BusError, SerialBus};
use armature_core::dynamixel::bus::ServoBus as _;
use armature_core::dynamixel::ServoId;
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::time::Duration;

#[test]
fn a_status_with_a_short_length_field_is_an_error_not_a_panic() {
    let (mut master, slave) = TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    let mut bus = SerialBus::open(path.as_ref(), 1_000_000).unwrap();
    bus.set_retries(0);
    let far_end = std::thread::spawn(move || {
        master.set_timeout(Duration::from_millis(500)).unwrap();
        let mut request = [0u8; 10];
        master.read_exact(&mut request).unwrap();
        // FF FF FD 00, ID 1, LEN 1 (a status needs at least 4), then bytes that will never add up.
        master
            .write_all(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x01, 0x00, 0x55, 0x00, 0x00])
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
        drop(slave);
    });
    let result = bus.ping(ServoId::new(1).unwrap());
    far_end.join().unwrap();
    match result {
        Err(BusError::Corrupt { .. } | BusError::Timeout { .. }) => {}
        other => panic!("expected a missing or corrupt answer, got {other:?}"),
    }
}
