//! Each injected fault as a dynamixel2 client sees it: a dropped or late response is a
//! timeout, a corrupted one a checksum error, a silent servo goes missing from a scan, a
//! hardware error raises the alert bit; and the same seed gives the same faults. The line
//! noise (truncate, junk, garble) also as the raw bytes a client reads from the pty, and as
//! core's receiver takes them.

mod common;

use std::time::{Duration, Instant};

use armature_core::dynamixel::control_table::{self as table, XM430_W350};
use armature_core::dynamixel::{self as dxl, ErrorField, FrameError, Instruction, Receiver};
use armature_sim::{parse_faults, BusConfig, Fault, FaultKind, FaultTarget, Garbling};
use common::*;

fn with_faults(ids: &[u8], faults: &str, seed: u64) -> armature_sim::VirtualBus {
    let config = BusConfig {
        faults: parse_faults(faults).unwrap(),
        seed,
        ..BusConfig::new(ids, &XM430_W350).unwrap()
    };
    start(config)
}

#[test]
fn a_dropped_response_is_a_timeout() {
    let bus = with_faults(&[1, 2], "drop@2", 0);
    let mut c = open(&bus);
    assert!(is_timeout(&c.ping(2).unwrap_err()));
    assert_eq!(c.ping(1).unwrap().motor_id, 1);
    // The instruction itself was carried out: only the answer was lost.
    assert!(is_timeout(&c.write_u8(2, table::LED.0, 1).unwrap_err()));
    assert_eq!(bus.read_item(id(2), table::LED), Some(1));
}

#[test]
fn a_corrupted_response_is_a_checksum_error() {
    let bus = with_faults(&[1], "corrupt@1:n=2", 3);
    let mut c = open(&bus);
    for _ in 0..2 {
        let e = c.read_u32(1, table::PRESENT_POSITION.0).unwrap_err();
        assert!(is_bad_checksum(&e), "{e:?}");
    }
    assert_eq!(c.read_u32(1, table::PRESENT_POSITION.0).unwrap().data, 2048);
}

#[test]
fn a_late_response_misses_the_clients_timeout() {
    let bus = with_faults(&[1], "delay@1:ms=60:n=1:after=1", 0);
    let mut c = open(&bus);
    assert_eq!(c.ping(1).unwrap().motor_id, 1);
    assert!(is_timeout(&c.ping(1).unwrap_err()));
    // Let the late answer land, then carry on as before.
    std::thread::sleep(Duration::from_millis(80));
    assert_eq!(c.ping(1).unwrap().motor_id, 1);
}

#[test]
fn a_silent_servo_goes_missing() {
    let bus = with_faults(&[1, 2, 3], "silent@3:after=2", 0);
    let mut c = open(&bus);
    assert_eq!(c.ping(3).unwrap().motor_id, 3);
    assert_eq!(c.read_u8(3, table::ID.0).unwrap().data, 3);
    assert!(is_timeout(&c.ping(3).unwrap_err()));
    let found: Vec<u8> = c
        .scan()
        .unwrap()
        .into_iter()
        .map(|r| r.unwrap().motor_id)
        .collect();
    assert_eq!(found, [1, 2]);
    // Silent from the start when armed at once.
    let bus = with_faults(&[1, 2], "silent@2", 0);
    let mut c = open(&bus);
    assert!(is_timeout(&c.ping(2).unwrap_err()));
    assert_eq!(c.ping(1).unwrap().motor_id, 1);
}

#[test]
fn hardware_errors_raise_the_alert_and_shut_down() {
    let bus = with_faults(
        &[1, 2, 3],
        "overheating@1:after=1,overload@2:after=1,input-voltage@3:after=1",
        0,
    );
    let mut c = open(&bus);
    for (n, bit) in [(1u8, 0x04u8), (2, 0x20), (3, 0x01)] {
        c.write_u8(n, table::TORQUE_ENABLE.0, 1)
            .map(|r| assert!(!r.alert))
            .unwrap();
        let r = c.read_u8(n, table::HARDWARE_ERROR_STATUS.0).unwrap();
        assert!(r.alert, "servo {n}");
        assert_eq!(r.data, bit, "servo {n}");
        assert_eq!(c.read_u8(n, table::TORQUE_ENABLE.0).unwrap().data, 0);
        assert_eq!(
            motor_error(&c.write_u8(n, table::TORQUE_ENABLE.0, 1).unwrap_err()),
            Some((1, true))
        );
    }
}

#[test]
fn the_same_seed_drops_the_same_responses() {
    // What the bus decided, not what the client saw: a machine busy elsewhere can also make
    // a response miss the client's 34 ms.
    let dropped = |seed: u64| -> Vec<usize> {
        let bus = with_faults(&[1], "drop@1:p=0.5", seed);
        let mut c = open(&bus);
        let answered = (0..10).filter(|_| c.ping(1).is_ok()).count();
        let events = bus.fault_events();
        assert!(events
            .iter()
            .all(|e| e.servo == id(1) && e.kind == FaultKind::Drop));
        assert!(answered <= 10 - events.len());
        // Which of the ten pings lost their answers, by their place in the log.
        let log = bus.log();
        events
            .iter()
            .map(|e| log.iter().filter(|l| l.at <= e.at).count())
            .collect()
    };
    let a = dropped(42);
    assert_eq!(a, dropped(42));
    assert!(!a.is_empty() && a.len() < 10, "{a:?}");
    assert_ne!(a, dropped(43));
}

#[test]
fn faults_on_servos_not_on_the_bus_are_refused() {
    let config = BusConfig {
        faults: parse_faults("drop@9").unwrap(),
        ..BusConfig::new(&[1], &XM430_W350).unwrap()
    };
    let err = armature_sim::VirtualBus::start(config).unwrap_err();
    assert!(err.to_string().contains("no servo 9"), "{err}");
}

fn ping_frame(n: u8) -> Vec<u8> {
    let mut buf = [0u8; 16];
    let len = dxl::ping(&mut buf, id(n)).unwrap();
    buf[..len].to_vec()
}

/// Servo `n`'s intact answer to a ping, as core encodes it: an XM430-W350 is model 1020
/// with firmware 52.
fn ping_reply(n: u8) -> Vec<u8> {
    let mut buf = [0u8; 32];
    let len = dxl::encode_status(&mut buf, id(n), ErrorField::OK, &[0xFC, 0x03, 52]).unwrap();
    buf[..len].to_vec()
}

/// A client that reads the pty's bytes as they come, with no protocol in the way.
type Raw = dynamixel2::serial2::SerialPort;

fn raw_client(bus: &armature_sim::VirtualBus) -> Raw {
    let mut port = open(bus).into_serial_port();
    port.set_read_timeout(Duration::from_millis(50)).unwrap();
    port
}

/// What the bus sends for a ping of servo 1, as a raw client reads it. Servo 2's answer to a
/// ping sent straight after marks the end: a pty keeps order, so all before the marker is
/// servo 1's answer, however cut short or padded, and no silence has to be timed to end it.
fn answer_of_servo_1(port: &Raw) -> Vec<u8> {
    let marker = ping_reply(2);
    let mut request = ping_frame(1);
    request.extend(ping_frame(2));
    port.write_all(&request).unwrap();
    let end = Instant::now() + Duration::from_secs(5);
    let mut got = Vec::new();
    let mut buf = [0u8; 256];
    // Only servo 2's answer carries ID 2 and only one header, so the bytes end with it when
    // all of it, and all that came before, has arrived.
    while !got.ends_with(&marker) {
        assert!(
            Instant::now() < end,
            "no answer from servo 2 after {got:02X?}"
        );
        match port.read(&mut buf) {
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("reading the pty: {e}"),
        }
    }
    got.truncate(got.len() - marker.len());
    got
}

type Received = Vec<Result<u8, FrameError>>;

/// What core's receiver reports for `broken`: before the line goes quiet, when it does
/// (`line_idle`), and for servo 2's intact answer pushed after.
fn receive(broken: &[u8]) -> (Received, Received, Received, usize) {
    fn drain(rx: &mut Receiver<256>) -> Received {
        std::iter::from_fn(|| rx.next_frame().map(|f| f.map(|f| f.id.get()))).collect()
    }
    let mut rx = Receiver::<256>::new();
    assert_eq!(rx.push(broken), broken.len());
    let before = drain(&mut rx);
    rx.line_idle();
    let idle = drain(&mut rx);
    let skipped = rx.skipped();
    rx.push(&ping_reply(2));
    (before, idle, drain(&mut rx), skipped)
}

/// Servo 1's answers to `times` pings on a bus with `kind` striking each one, as a raw
/// client reads them, each with the garbling its fault event reports.
fn every_answer_struck(kind: FaultKind, seed: u64, times: usize) -> Vec<(Vec<u8>, Garbling)> {
    let bus = start(
        BusConfig::new(&[1, 2], &XM430_W350)
            .unwrap()
            .with_fault(Fault::new(kind, FaultTarget::Servo(id(1))))
            .with_seed(seed),
    );
    let port = raw_client(&bus);
    let answers: Vec<Vec<u8>> = (0..times).map(|_| answer_of_servo_1(&port)).collect();
    let events = bus.fault_events();
    assert_eq!(events.len(), times);
    answers
        .into_iter()
        .zip(events)
        .map(|(got, e)| {
            assert_eq!((e.servo, e.kind), (id(1), kind), "{e:?}");
            (got, e.garbling.expect("line noise says what it did"))
        })
        .collect()
}

#[test]
fn a_clean_answer_on_the_wire_is_what_core_encodes() {
    // The reference every line-noise test below compares with.
    let bus = with_faults(&[1, 2], "", 0);
    let port = raw_client(&bus);
    for _ in 0..3 {
        assert_eq!(answer_of_servo_1(&port), ping_reply(1));
    }
    assert!(bus.fault_events().is_empty());
}

#[test]
fn a_truncated_answer_is_a_prefix_the_receiver_gives_up_on_at_idle() {
    let reply = ping_reply(1);
    let answers = every_answer_struck(FaultKind::Truncate, 1, 30);
    for (got, g) in &answers {
        assert!(!got.is_empty() && got.len() < reply.len(), "{got:02X?}");
        assert_eq!(got[..], reply[..got.len()]);
        assert_eq!(*g, Garbling::Truncate { kept: got.len() });
        let (before, idle, after, skipped) = receive(got);
        // It waits for the rest while the line is busy, and gives up when it goes quiet;
        // three bytes or fewer are not yet a header, only noise to skip.
        assert_eq!(before, []);
        if got.len() < 4 {
            assert_eq!((&idle[..], skipped), (&[][..], got.len()));
        } else {
            let want = FrameError::Truncated {
                received: got.len(),
                expected: if got.len() < 7 { 7 } else { reply.len() },
            };
            assert_eq!(idle, [Err(want)], "{got:02X?}");
        }
        assert_eq!(after, [Ok(2)]);
    }
    let mut lengths: Vec<usize> = answers.iter().map(|(got, _)| got.len()).collect();
    lengths.sort_unstable();
    lengths.dedup();
    assert!(lengths.len() >= 5, "cut at random places: {lengths:?}");
}

#[test]
fn truncate_takes_after_and_n_as_drop_does() {
    let bus = with_faults(&[1, 2], "truncate@1:after=3:n=2", 4);
    let port = raw_client(&bus);
    let reply = ping_reply(1);
    let cut: Vec<bool> = (0..7).map(|_| answer_of_servo_1(&port) != reply).collect();
    assert_eq!(cut, [false, false, false, true, true, false, false]);
    assert_eq!(bus.fault_events().len(), 2);
    // A dynamixel2 client waits for the rest of the frame and times out, then takes the
    // next answer whole.
    let bus = with_faults(&[1, 2], "truncate@1:n=1", 4);
    let mut c = open(&bus);
    assert!(is_timeout(&c.ping(1).unwrap_err()));
    assert_eq!(ping_with_time_to_spare(&mut c), [0xFC, 0x03, 52]);
}

/// Pings servo 1 with dynamixel2's own writer and reader, with a deadline of seconds rather
/// than its 34 ms, so a loaded machine cannot turn a slow answer into a failure; returns
/// the answer's parameters.
fn ping_with_time_to_spare(c: &mut Client) -> Vec<u8> {
    // The writer also empties dynamixel2's read buffer, as every transfer does.
    c.write_instruction(1, Instruction::Ping.code(), 0, |_| ())
        .unwrap();
    let answer = c
        .read_status_response_deadline(Instant::now() + Duration::from_secs(2))
        .unwrap();
    assert_eq!(answer.packet_id(), 1);
    answer.parameters().to_vec()
}

#[test]
fn junk_comes_before_the_intact_answer_and_never_makes_a_header() {
    let reply = ping_reply(1);
    let answers = every_answer_struck(FaultKind::Junk, 2, 40);
    for (got, g) in &answers {
        let n = got.len().saturating_sub(reply.len());
        assert!((1..=8).contains(&n), "{got:02X?}");
        assert_eq!(got[n..], reply);
        let Garbling::Junk(j) = g else {
            panic!("{g:?}")
        };
        assert_eq!(j.bytes(), &got[..n]);
        let (before, idle, after, skipped) = receive(got);
        assert_eq!(
            (before, idle, after, skipped),
            (vec![Ok(1)], vec![], vec![Ok(2)], n)
        );
    }
    // The only headers on the whole line, junk, answers and markers together, are the
    // answers' own: two an exchange.
    let line: Vec<u8> = answers
        .iter()
        .flat_map(|(got, _)| [got.clone(), ping_reply(2)].concat())
        .collect();
    let headers = line.windows(3).filter(|w| *w == [0xFF, 0xFF, 0xFD]).count();
    assert_eq!(headers, 2 * answers.len());
    // A dynamixel2 client skips the junk and takes the answer.
    let bus = with_faults(&[1], "junk@1", 2);
    let mut c = open(&bus);
    for _ in 0..5 {
        assert_eq!(ping_with_time_to_spare(&mut c), [0xFC, 0x03, 52]);
    }
    assert_eq!(bus.fault_events().len(), 5);
}

/// What a garbled answer looks like on the wire, told from the bytes alone.
#[derive(Debug, PartialEq)]
enum Seen {
    Flip,
    Truncate,
    Junk,
}

fn seen(got: &[u8], reply: &[u8]) -> Seen {
    if got.len() == reply.len() {
        let bits: u32 = got
            .iter()
            .zip(reply)
            .map(|(a, b)| (a ^ b).count_ones())
            .sum();
        assert_eq!(bits, 1, "{got:02X?}");
        Seen::Flip
    } else if got.len() < reply.len() {
        assert_eq!(got, &reply[..got.len()]);
        Seen::Truncate
    } else {
        assert!(
            got.ends_with(reply) && got.len() - reply.len() <= 8,
            "{got:02X?}"
        );
        Seen::Junk
    }
}

#[test]
fn garble_is_a_flipped_bit_a_cut_or_junk_as_the_wire_shows() {
    let reply = ping_reply(1);
    let mut count = [0; 3];
    for (got, g) in &every_answer_struck(FaultKind::Garble, 3, 45) {
        let s = seen(got, &reply);
        let (before, idle, after, _) = receive(got);
        match (&s, g) {
            (Seen::Flip, Garbling::Flip { at, mask }) => {
                count[0] += 1;
                assert_eq!(got[*at] ^ reply[*at], *mask);
                assert!(*at >= 7, "the length field is left alone: {at}");
                assert!(
                    matches!(before[0], Err(FrameError::BadCrc { .. })),
                    "{before:?}"
                );
            }
            (Seen::Truncate, Garbling::Truncate { kept }) => {
                count[1] += 1;
                assert_eq!(*kept, got.len());
                assert_eq!(before, []);
            }
            (Seen::Junk, Garbling::Junk(j)) => {
                count[2] += 1;
                assert_eq!(j.bytes().len() + reply.len(), got.len());
                assert_eq!((&before[..], &idle[..]), (&[Ok(1)][..], &[][..]));
            }
            _ => panic!("the wire shows {s:?}, the event says {g:?}"),
        }
        assert_eq!(after.last(), Some(&Ok(2)), "{got:02X?}: {after:?}");
    }
    assert!(
        count.iter().all(|&n| n >= 8),
        "flip, truncate, junk: {count:?}"
    );
}

#[test]
fn the_same_seed_garbles_the_same_bytes() {
    let run = |seed: u64| {
        let bus = with_faults(&[1, 2], "garble@1:p=0.5", seed);
        let port = raw_client(&bus);
        let answers: Vec<Vec<u8>> = (0..20).map(|_| answer_of_servo_1(&port)).collect();
        let events: Vec<_> = bus
            .fault_events()
            .iter()
            .map(|e| (e.servo, e.kind, e.garbling))
            .collect();
        (answers, events)
    };
    let (answers, events) = run(21);
    assert!(!events.is_empty() && events.len() < 20, "{}", events.len());
    let garbled = answers.iter().filter(|a| **a != ping_reply(1)).count();
    assert_eq!(garbled, events.len());
    assert_eq!(run(21), (answers.clone(), events));
    assert_ne!(run(22).0, answers);
}
