//! Unit tests of fault injection: the text form parsed and printed back, its errors, the
//! seeded generator, and what each line-noise kind does to a reply's bytes.

use super::*;

fn id(n: u8) -> ServoId {
    ServoId::new(n).unwrap()
}

#[test]
fn parses_every_kind() {
    let faults = parse_faults(
        "drop@2:p=0.1, corrupt@*:n=3,delay@1:ms=80:after=5,silent@3:after=10,\
         overheating@2:after=4,overload@4,input-voltage@5,electrical-shock@6,motor-encoder@7",
    )
    .unwrap();
    assert_eq!(faults.len(), 9);
    assert_eq!(
        faults[0],
        Fault::new(FaultKind::Drop, FaultTarget::Servo(id(2))).probability(0.1)
    );
    assert_eq!(
        faults[1],
        Fault::new(FaultKind::Corrupt, FaultTarget::All).count(3)
    );
    assert_eq!(
        faults[2],
        Fault::new(
            FaultKind::Delay(Duration::from_millis(80)),
            FaultTarget::Servo(id(1))
        )
        .after(5)
    );
    assert_eq!(faults[3].kind, FaultKind::Silent);
    assert_eq!(faults[3].after, 10);
    assert_eq!(
        faults[4].kind,
        FaultKind::Hardware(HardwareError::Overheating)
    );
    assert_eq!(
        faults[8].kind,
        FaultKind::Hardware(HardwareError::MotorEncoder)
    );
}

#[test]
fn display_parses_back() {
    for spec in [
        "drop@2:p=0.25",
        "delay@*:ms=60:after=3:n=2",
        "overload@9:after=1",
        "truncate@1:after=2:p=0.5:n=4",
        "junk@*",
        "garble@*:p=0.1",
    ] {
        let f: Fault = spec.parse().unwrap();
        assert_eq!(f.to_string(), spec);
        assert_eq!(f.to_string().parse::<Fault>().unwrap(), f);
    }
}

#[test]
fn rejects_nonsense_with_a_reason() {
    for spec in [
        "drop",
        "explode@1",
        "drop@253",
        "drop@x",
        "drop@1:p=2",
        "drop@1:p=x",
        "drop@1:after=-1",
        "drop@1:ms=5",
        "drop@1:frequency=3",
        "silent@1:n=2",
        "drop@1:after",
        "truncate",
        "truncate@",
        "truncate@1:p=1.5",
        "truncate@1:ms=5",
        "junk@x",
        "junk@1:n=-2",
        "junk@1:n=",
        "junk@1:bytes=3",
        "garble@253",
        "garble@1:p=nan",
        "garble@1:after=1.5",
        "garble@1:kind=flip",
        "garble-ish@1",
    ] {
        let err = spec.parse::<Fault>().unwrap_err();
        assert!(matches!(err, SimError::BadFault { .. }), "{spec}: {err}");
        assert!(err.to_string().contains(spec), "{err}");
    }
    assert!(parse_faults("").unwrap().is_empty());
}

#[test]
fn rng_is_deterministic_and_spread() {
    let mut a = Rng::new(7);
    let mut b = Rng::new(7);
    let xs: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
    let ys: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
    assert_eq!(xs, ys);
    let mut r = Rng::new(1);
    let hits = (0..10_000).filter(|_| r.chance(0.3)).count();
    assert!((2700..3300).contains(&hits), "{hits}");
    assert!(r.chance(1.0) && !r.chance(0.0));
    assert!((0..100).all(|_| r.below(5) < 5));
}

#[test]
fn parses_the_line_noise_kinds_with_their_options() {
    let faults =
        parse_faults("truncate@1:after=2:p=0.5:n=4, JUNK@*:n=1 ,garble@*:p=0.1,garble@3:after=7")
            .unwrap();
    assert_eq!(
        faults,
        [
            Fault::new(FaultKind::Truncate, FaultTarget::Servo(id(1)))
                .after(2)
                .probability(0.5)
                .count(4),
            Fault::new(FaultKind::Junk, FaultTarget::All).count(1),
            Fault::new(FaultKind::Garble, FaultTarget::All).probability(0.1),
            Fault::new(FaultKind::Garble, FaultTarget::Servo(id(3))).after(7),
        ]
    );
    assert!(faults.iter().all(|f| f.kind.is_per_response()));
}

#[test]
fn bad_options_on_the_line_noise_kinds_say_what_is_wrong() {
    for (spec, reason) in [
        ("garble@1:ms=5", "ms= only applies to delay"),
        ("truncate@1:p=1.5", "not between 0 and 1"),
        ("junk@1:n=x", "n=\"x\" is not a whole number"),
        ("junk@1:after=-3", "after=\"-3\" is not a whole number"),
        (
            "delay@1:ms=100000000000",
            "ms=\"100000000000\" is too large (at most 4294967295)",
        ),
        ("garble@x", "target \"x\" is not a servo ID"),
        ("truncate@1:length=3", "unknown option \"length\""),
        ("trunc@1", "unknown fault kind \"trunc\""),
    ] {
        let err = spec.parse::<Fault>().unwrap_err().to_string();
        assert!(err.contains(spec) && err.contains(reason), "{spec}: {err}");
    }
}

#[test]
fn no_spec_makes_the_parser_panic() {
    // Pieces of the syntax, numbers on and past the edges, and bytes that are not ASCII,
    // strung together at random: every result is a fault that prints and parses back
    // as itself, or an error naming the text.
    const PIECES: [&str; 32] = [
        "drop",
        "corrupt",
        "truncate",
        "junk",
        "garble",
        "delay",
        "silent",
        "overload",
        "@",
        "*",
        "1",
        "252",
        "253",
        "-1",
        ":",
        "=",
        "p",
        "n",
        "after",
        "ms",
        "0.5",
        "nan",
        "inf",
        "1e400",
        "4294967296",
        ",",
        " ",
        "\u{e9}",
        "\u{0}",
        "::",
        "==",
        "\u{1F600}",
    ];
    let mut rng = Rng::new(11);
    for _ in 0..20_000 {
        let spec: String = (0..1 + rng.below(9))
            .map(|_| PIECES[rng.below(PIECES.len())])
            .collect();
        match parse_faults(&spec) {
            Ok(faults) => {
                for f in faults {
                    assert_eq!(f.to_string().parse::<Fault>().unwrap(), f, "{spec:?}");
                }
            }
            Err(e) => assert!(matches!(e, SimError::BadFault { .. }), "{spec:?}: {e}"),
        }
    }
}

/// Servo 1's answer to a ping, as an XM430-W350 (model 1020, firmware 52) gives it.
fn ping_reply() -> Vec<u8> {
    let mut buf = [0u8; 32];
    let n = armature_core::dynamixel::encode_status(
        &mut buf,
        id(1),
        armature_core::dynamixel::ErrorField::OK,
        &[0xFC, 0x03, 52],
    )
    .unwrap();
    buf[..n].to_vec()
}

/// What a strike of `kind` with generator `rng` puts on the wire for the ping reply.
fn strike(kind: FaultKind, rng: &mut Rng) -> (Garbling, Vec<u8>) {
    let mut frame = ping_reply();
    let g = Garbling::draw(kind, frame.len(), rng).unwrap();
    let mut wire = Vec::new();
    g.apply(&mut frame, &mut wire);
    wire.extend(frame);
    (g, wire)
}

/// What core's receiver makes of `bytes` on a line that then goes quiet: each frame's ID
/// or error, and how many bytes it skipped as noise.
fn received(bytes: &[u8]) -> (Vec<Result<u8, FrameError>>, usize) {
    use armature_core::dynamixel::Receiver;
    let mut rx = Receiver::<64>::new();
    assert_eq!(rx.push(bytes), bytes.len());
    let mut out = Vec::new();
    for idle in [false, true] {
        if idle {
            rx.line_idle();
        }
        while let Some(f) = rx.next_frame() {
            out.push(f.map(|f| f.id.get()));
        }
    }
    (out, rx.skipped())
}

use armature_core::dynamixel::FrameError;

/// Start of every `FF FF FD` in `bytes`.
fn headers(bytes: &[u8]) -> Vec<usize> {
    (0..bytes.len())
        .filter(|&i| bytes.get(i..i + 3) == Some(&[0xFF, 0xFF, 0xFD][..]))
        .collect()
}

#[test]
fn a_truncated_reply_is_a_proper_prefix_of_every_length() {
    let reply = ping_reply();
    let mut rng = Rng::new(5);
    let mut lengths = std::collections::BTreeSet::new();
    for _ in 0..500 {
        let (g, wire) = strike(FaultKind::Truncate, &mut rng);
        assert_eq!(g, Garbling::Truncate { kept: wire.len() });
        assert!(reply.starts_with(&wire), "{wire:02X?}");
        lengths.insert(wire.len());
        // Three bytes or fewer are not yet a header: the receiver drops them as noise.
        let (frames, skipped) = received(&wire);
        if wire.len() < 4 {
            assert_eq!((frames, skipped), (vec![], wire.len()));
        } else {
            assert!(
                matches!(frames[..], [Err(FrameError::Truncated { received, .. })] if received == wire.len()),
                "{frames:?}"
            );
        }
    }
    assert_eq!(lengths, (1..reply.len()).collect());
}

#[test]
fn junk_is_one_to_eight_bytes_never_part_of_a_header() {
    let reply = ping_reply();
    let mut rng = Rng::new(6);
    let mut lengths = std::collections::BTreeSet::new();
    let mut seen = [false; 256];
    for _ in 0..2000 {
        let (g, wire) = strike(FaultKind::Junk, &mut rng);
        let Garbling::Junk(junk) = g else {
            panic!("{g:?}")
        };
        let n = junk.bytes().len();
        lengths.insert(n);
        assert_eq!(wire[..n], *junk.bytes());
        assert_eq!(wire[n..], reply);
        for &b in junk.bytes() {
            seen[usize::from(b)] = true;
        }
        // After the tail of a frame that ended in FF FF, and before the reply, the only
        // header is the reply's.
        let mut line = vec![0xFF, 0xFF];
        line.extend(&wire);
        assert_eq!(headers(&line), [2 + n], "{line:02X?}");
        let (frames, skipped) = received(&wire);
        assert_eq!(frames, [Ok(1)]);
        assert_eq!(skipped, n);
    }
    assert_eq!(lengths, (1..=MAX_JUNK).collect());
    // Every other value turns up: the junk is random, not a fixed filler.
    assert_eq!(seen.iter().filter(|&&s| !s).count(), 1);
}

#[test]
fn garble_flips_one_bit_truncates_or_adds_junk_about_equally() {
    let reply = ping_reply();
    let mut rng = Rng::new(7);
    let (mut flips, mut cuts, mut junks) = (0, 0, 0);
    let mut bits = 0u8;
    for _ in 0..3000 {
        let (g, wire) = strike(FaultKind::Garble, &mut rng);
        match g {
            Garbling::Flip { at, mask } => {
                flips += 1;
                bits |= mask;
                assert_eq!(mask.count_ones(), 1, "{mask:#04x}");
                assert!((7..reply.len()).contains(&at), "{at}");
                let differ: Vec<usize> =
                    (0..reply.len()).filter(|&i| wire[i] != reply[i]).collect();
                assert_eq!(differ, [at]);
                assert!(matches!(
                    received(&wire).0[0],
                    Err(FrameError::BadCrc { .. })
                ));
            }
            Garbling::Truncate { kept } => {
                cuts += 1;
                assert_eq!(wire, reply[..kept]);
            }
            Garbling::Junk(j) => {
                junks += 1;
                assert_eq!(wire[j.bytes().len()..], reply);
            }
        }
    }
    for n in [flips, cuts, junks] {
        assert!((900..1100).contains(&n), "{flips} {cuts} {junks}");
    }
    assert_eq!(bits, 0xFF, "every bit gets flipped");
}

#[test]
fn corrupt_changes_one_byte_after_the_length_as_it_always_did() {
    let reply = ping_reply();
    for seed in 0..200 {
        let (g, wire) = strike(FaultKind::Corrupt, &mut Rng::new(seed));
        // The draws corrupt made before the garbling kinds came, so old seeds replay.
        let mut old = Rng::new(seed);
        let at = 7 + old.below(reply.len() - 7);
        let mask = 1 + old.below(255) as u8;
        assert_eq!(g, Garbling::Flip { at, mask });
        let mut want = reply.clone();
        want[at] ^= mask;
        assert_eq!(wire, want);
    }
}

#[test]
fn the_same_seed_garbles_the_same_way() {
    let run = |seed: u64| -> Vec<(Garbling, Vec<u8>)> {
        let mut rng = Rng::new(seed);
        [FaultKind::Garble, FaultKind::Truncate, FaultKind::Junk]
            .iter()
            .cycle()
            .take(60)
            .map(|&k| strike(k, &mut rng))
            .collect()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn only_line_noise_touches_the_bytes() {
    let mut rng = Rng::new(0);
    for kind in [
        FaultKind::Drop,
        FaultKind::Delay(DEFAULT_DELAY),
        FaultKind::Silent,
        FaultKind::Hardware(HardwareError::Overload),
    ] {
        assert_eq!(Garbling::draw(kind, 14, &mut rng), None, "{kind:?}");
    }
    // And drawing nothing leaves the generator where it was.
    assert_eq!(rng.next_u64(), Rng::new(0).next_u64());
    // A frame some earlier fault left empty or short cannot make a strike panic.
    for len in 0..3 {
        for kind in [FaultKind::Corrupt, FaultKind::Truncate, FaultKind::Garble] {
            let mut frame = vec![0xAA; len];
            let g = Garbling::draw(kind, len, &mut rng).unwrap();
            g.apply(&mut frame, &mut Vec::new());
            assert!(frame.len() <= len.max(1));
        }
    }
}
