use dcil_core::format::{self, BlobView, LoadError, LoadedPolicy, Meta, MetaView};
use dcil_core::{MlpParams, TimeoutRule};
use dcil_tests::*;

/// The view decodes every field the encoder wrote.
fn assert_view_is(view: &MetaView<'_>, m: &Meta) {
    let v = |r: format::F32s<'_>| r.iter().collect::<Vec<f32>>();
    assert_eq!(view.arch, m.arch);
    assert_eq!(&view.goal_space[..], &m.goal_space[..]);
    assert_eq!(view.goal_encoding, m.goal_encoding);
    assert_eq!(v(view.norm_mean), &m.norm_mean[..]);
    assert_eq!(v(view.norm_inv_std), &m.norm_inv_std[..]);
    assert_eq!(view.norm_clip, m.norm_clip);
    assert_eq!(v(view.action_low), &m.action_low[..]);
    assert_eq!(v(view.action_high), &m.action_high[..]);
    assert_eq!(view.skill_count(), m.skills.len());
    for (got, want) in view.skills().zip(&m.skills) {
        assert_eq!(v(got.start), &want.start[..]);
        assert_eq!(v(got.goal), &want.goal[..]);
        assert_eq!((got.eps, got.budget), (want.eps, want.budget));
    }
    assert_eq!(view.skills().count(), m.skills.len());
    assert_eq!(v(view.golden_input), &m.golden_input[..]);
    assert_eq!(v(view.golden_output), &m.golden_output[..]);
    assert_eq!(view.seed, m.provenance.seed);
    assert_eq!(view.config_hash, m.provenance.config_hash);
    assert_eq!(view.code_rev, m.provenance.code_rev.as_str());
}

/// The metadata bytes of a blob.
fn meta_bytes(blob: &[u8]) -> &[u8] {
    let len = u32::from_le_bytes(blob[8..12].try_into().unwrap()) as usize;
    &blob[16..16 + len]
}

type Loaded<'w> = LoadedPolicy<'w, S, G, IN, H1, H2, A, N>;

fn load(blob: &[u8]) -> Result<(), LoadError> {
    let mut params = Params::ZERO;
    format::load_into::<S, G, IN, H1, H2, A, N>(blob, &mut params).map(|_| ())
}

#[test]
fn round_trip_reproduces_weights_meta_and_actions() {
    let p = params(42);
    let meta = meta(&p);
    let blob = encode(&meta, &flat_weights(&p));
    let view = BlobView::parse(&blob).unwrap();
    assert_view_is(view.meta(), &meta);
    assert_eq!(view.weights_offset() % 4, 0);
    assert_eq!(
        view.weights().unwrap().iter().collect::<Vec<_>>(),
        flat_weights(&p)
    );

    let mut params = Params::ZERO;
    let loaded: Loaded<'_> = format::load_into(&blob, &mut params).unwrap();
    assert_eq!(loaded.provenance, meta.provenance);
    assert_eq!(loaded.skills.len(), 4);
    assert_eq!(loaded.skills.initial_state(), &[0.6, 0.5, -0.18]);
    assert_eq!(
        loaded.skills.get(2).map(|s| s.start),
        Some([2.93, 0.29, 0.2])
    );
    let reference = policy(&p);
    for k in 0..50 {
        let x = [
            k as f32 * 0.1,
            5.0 - k as f32 * 0.1,
            k as f32 * 0.3 - 6.0,
            1.0,
            4.0,
        ];
        assert_eq!(
            act(&loaded.policy, &x)[0].to_bits(),
            act(&reference, &x)[0].to_bits()
        );
    }
    let mut chain =
        dcil_core::SkillChain::new(&loaded.skills, &loaded.goal_space, TimeoutRule::Continue);
    chain.start();
    assert_eq!(chain.step(&[1.76, 0.24]).active.map(|a| a.0), Some(1));
}

#[test]
fn same_inputs_give_the_same_bytes() {
    assert_eq!(sample_blob(), sample_blob());
}

#[test]
fn in_place_load_uses_the_callers_weights() {
    let blob = sample_blob();
    let view = BlobView::parse(&blob).unwrap();
    let weights: Vec<f32> = view.weights().unwrap().iter().collect();
    let loaded: Loaded<'_> = format::load_in_place(&blob, &weights).unwrap();
    let dcil_core::Actor::F32(mlp) = loaded.policy.actor() else {
        panic!("an f32 blob loads an f32 network")
    };
    assert!(std::ptr::eq(
        mlp.l1.weights().as_flattened().as_ptr(),
        weights.as_ptr()
    ));
    let mut other = weights.clone();
    other[7] = f32::from_bits(other[7].to_bits() ^ 1);
    assert_eq!(
        format::load_in_place::<S, G, IN, H1, H2, A, N>(&blob, &other).unwrap_err(),
        LoadError::WeightViewMismatch { index: 7 }
    );
    assert_eq!(
        format::load_in_place::<S, G, IN, H1, H2, A, N>(&blob, &weights[1..]).unwrap_err(),
        LoadError::WeightViewMismatch {
            index: weights.len()
        }
    );
}

#[test]
fn every_single_bit_flip_is_refused() {
    let blob = sample_blob();
    let mut copy = blob.clone();
    for byte in 0..blob.len() {
        for bit in 0..8 {
            copy[byte] ^= 1 << bit;
            assert!(
                load(&copy).is_err(),
                "flip of bit {bit} in byte {byte} was accepted"
            );
            copy[byte] ^= 1 << bit;
        }
    }
    assert!(load(&copy).is_ok());
}

#[test]
fn every_truncation_is_refused() {
    let blob = sample_blob();
    for len in 0..blob.len() {
        let err = load(&blob[..len]).unwrap_err();
        assert!(
            matches!(
                err,
                LoadError::Truncated { .. } | LoadError::BadMagic { .. }
            ),
            "truncation to {len} gave {err:?}"
        );
    }
    let mut longer = blob.clone();
    longer.push(0);
    assert!(matches!(
        load(&longer).unwrap_err(),
        LoadError::TrailingBytes { .. }
    ));
}

#[test]
fn header_errors_name_the_reason() {
    let blob = sample_blob();
    let mut b = blob.clone();
    b[0] = b'X';
    assert_eq!(
        load(&b).unwrap_err(),
        LoadError::BadMagic { found: *b"XCIL" }
    );
    let mut b = blob.clone();
    b[4] = 1;
    assert_eq!(
        load(&b).unwrap_err(),
        LoadError::UnsupportedVersion { found: 1 }
    );
    let mut b = blob.clone();
    b[6] = 2;
    assert_eq!(load(&b).unwrap_err(), LoadError::ReservedFlags { found: 2 });
    let mut b = blob.clone();
    let last = b.len() - 5;
    b[last] ^= 0x40;
    assert!(matches!(
        load(&b).unwrap_err(),
        LoadError::CrcMismatch { .. }
    ));
}

#[test]
fn shape_mismatch_with_the_compiled_type_is_refused() {
    let blob = sample_blob();
    let mut params = MlpParams::<IN, 8, H2, A>::ZERO;
    assert_eq!(
        format::load_into::<S, G, IN, 8, H2, A, N>(&blob, &mut params).unwrap_err(),
        LoadError::ShapeMismatch {
            what: "hidden width 1",
            expected: 8,
            found: 16
        }
    );
    let mut params = Params::ZERO;
    assert_eq!(
        format::load_into::<S, G, IN, H1, H2, A, 2>(&blob, &mut params).unwrap_err(),
        LoadError::ShapeMismatch {
            what: "skill capacity",
            expected: 2,
            found: 4
        }
    );
    let mut params = MlpParams::<6, H1, H2, A>::ZERO;
    assert_eq!(
        format::load_into::<4, G, 6, H1, H2, A, N>(&blob, &mut params).unwrap_err(),
        LoadError::ShapeMismatch {
            what: "state dimension",
            expected: 4,
            found: 3
        }
    );
}

/// Writes weights past the encoder's checks, as a buggy or hostile writer would.
fn with_weight(blob: &[u8], index: usize, value: f32) -> Vec<u8> {
    let view = BlobView::parse(blob).unwrap();
    let at = view.weights_offset() + 4 * index;
    let mut b = blob.to_vec();
    b[at..at + 4].copy_from_slice(&value.to_le_bytes());
    reseal(&mut b);
    b
}

#[test]
fn non_finite_weights_are_refused() {
    let blob = sample_blob();
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            load(&with_weight(&blob, 11, v)).unwrap_err(),
            LoadError::NonFinite {
                what: "weights",
                index: 11
            }
        );
    }
}

#[test]
fn a_golden_vector_that_does_not_reproduce_is_refused() {
    let blob = sample_blob();
    let view = BlobView::parse(&blob).unwrap();
    let last = view.weight_count() - 1;
    let b3 = view.weights().unwrap().get(last).unwrap();
    let err = load(&with_weight(&blob, last, b3 + 0.5)).unwrap_err();
    assert!(
        matches!(err, LoadError::GoldenMismatch { index: 0, .. }),
        "{err:?}"
    );
}

#[test]
fn the_encoder_refuses_what_the_loader_would() {
    let p = params(42);
    let mut m = meta(&p);
    m.norm_inv_std[2] = 0.0;
    let mut buf = vec![0u8; format::max_encoded_len(Params::ZERO.iter().count())];
    let err = format::encode_into(&m, &flat_weights(&p), &mut buf).unwrap_err();
    assert_eq!(
        err,
        format::EncodeError::Invalid(LoadError::InvalidValue {
            what: "normaliser inv_std",
            index: 2
        })
    );
    let mut w = flat_weights(&p);
    w[3] = f32::NAN;
    assert!(format::encode_into(&meta(&p), &w, &mut buf).is_err());
    assert!(format::encode_into(&meta(&p), &w[1..], &mut buf).is_err());
    let mut small = [0u8; 64];
    assert!(matches!(
        format::encode_into(&meta(&p), &flat_weights(&p), &mut small).unwrap_err(),
        format::EncodeError::BufferTooSmall { .. }
    ));
}

#[test]
fn varints_must_be_canonical_and_fit_their_type() {
    let blob = sample_blob();
    let meta = meta_bytes(&blob);
    assert!(MetaView::parse(meta).is_ok());
    // arch.state = 3 written in two bytes (0x83 0x00) is the same number, encoded longer.
    let mut long = vec![0x83, 0x00];
    long.extend_from_slice(&meta[1..]);
    assert_eq!(MetaView::parse(&long).unwrap_err(), LoadError::Decode);
    // The seed (42, one byte before the 9-byte config hash, the length and the 40-byte code
    // revision) as a 10-byte varint: u64::MAX fits, one bit more does not.
    let at = meta.len() - 40 - 1 - 9 - 1;
    assert_eq!(meta[at], 42);
    let with_seed = |seed: &[u8]| {
        let mut m = meta[..at].to_vec();
        m.extend_from_slice(seed);
        m.extend_from_slice(&meta[at + 1..]);
        m
    };
    let max = with_seed(&[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01]);
    assert_eq!(MetaView::parse(&max).unwrap().seed, u64::MAX);
    let over = with_seed(&[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x03]);
    assert_eq!(MetaView::parse(&over).unwrap_err(), LoadError::Decode);
    let eleven = with_seed(&[
        0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x81, 0x00,
    ]);
    assert_eq!(MetaView::parse(&eleven).unwrap_err(), LoadError::Decode);
}

#[test]
fn an_older_format_says_how_to_re_create_the_blob() {
    let mut b = sample_blob();
    b[4..6].copy_from_slice(&2u16.to_le_bytes());
    reseal(&mut b);
    let e = load(&b).unwrap_err();
    assert_eq!(e, LoadError::UnsupportedVersion { found: 2 });
    assert!(e.to_string().contains("dcil train --config"), "{e}");
}

#[test]
fn errors_display_their_reason() {
    let e = LoadError::ShapeMismatch {
        what: "hidden width 1",
        expected: 8,
        found: 16,
    };
    assert_eq!(
        e.to_string(),
        "hidden width 1: blob has 16, this policy type needs 8"
    );
    assert!(
        LoadError::UnsupportedVersion { found: 9 }
            .to_string()
            .contains("version 9")
    );
}

#[test]
fn worked_example_in_the_docs_is_true() {
    let blob = worked_example_blob();
    let dump = hex_dump(&blob);
    let docs = include_str!("../../docs/format.md");
    let begin = "<!-- worked-example-begin -->\n```text\n";
    let start = docs
        .find(begin)
        .expect("docs/format.md has the worked example")
        + begin.len();
    let end = start + docs[start..].find("```").unwrap();
    assert_eq!(&docs[start..end], dump, "docs/format.md must show:\n{dump}");
    let mut params = MlpParams::<5, 2, 2, 1>::ZERO;
    let loaded = format::load_into::<3, 2, 5, 2, 2, 1, 1>(&blob, &mut params).unwrap();
    assert_eq!(loaded.skills.len(), 1);
}

#[test]
fn a_manipulation_sized_state_fits_the_format() {
    // The Fetch layout: a 134-value state, a 4-value goal (xyz + a flag), 9 actions.
    const S: usize = 134;
    const G: usize = 4;
    const IN: usize = S + G;
    const A: usize = 9;
    let mut p = MlpParams::<IN, 8, 8, A>::ZERO;
    p.b3 = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8, 0.9];
    let n = dcil_core::ObsNormalizer::<IN>::identity(10.0);
    let b = dcil_core::ActionBounds::new([-1.0; A], [1.0; A]).unwrap();
    let pol: dcil_core::GoalPolicy<'_, S, G, IN, 8, 8, A> =
        dcil_core::GoalPolicy::new(n, p.view(), b).unwrap();
    let golden_input = [0.25f32; IN];
    let mut scratch = dcil_core::PolicyScratch::ZERO;
    scratch.input = golden_input;
    let mut out = [0.0; A];
    pol.act_on_input(&mut scratch, &mut out);
    fn v<const C: usize>(x: &[f32]) -> heapless::Vec<f32, C> {
        heapless::Vec::from_slice(x).unwrap()
    }
    let dims = [
        dcil_core::GoalDim::position(49),
        dcil_core::GoalDim::position(50),
        dcil_core::GoalDim::position(51),
        dcil_core::GoalDim::flag(133),
    ];
    let meta = format::Meta {
        arch: format::Arch {
            state: S as u16,
            goal: G as u16,
            hidden: [8, 8],
            action: A as u16,
        },
        goal_space: heapless::Vec::from_slice(&dims).unwrap(),
        goal_encoding: dcil_core::GoalEncoding::Relative,
        norm_mean: v(&n.mean),
        norm_inv_std: v(&n.inv_std),
        norm_clip: n.clip,
        action_low: v(b.low()),
        action_high: v(b.high()),
        skills: (0..format::MAX_SKILLS)
            .map(|k| format::SkillSpec {
                start: v(&[k as f32 * 0.01; S]),
                goal: v(&[0.5, 0.5, 0.8, 1.0]),
                eps: 0.05,
                budget: 25,
            })
            .collect(),
        golden_input: v(&golden_input),
        golden_output: v(&out),
        provenance: format::Provenance {
            seed: u64::MAX,
            config_hash: u64::MAX,
            code_rev: heapless::String::try_from("f".repeat(40).as_str()).unwrap(),
        },
    };
    let weights: Vec<f32> = p.iter().copied().collect();
    let blob = encode(&meta, &weights);
    assert!(blob.len() <= format::max_encoded_len(weights.len()));
    let mut params = MlpParams::<IN, 8, 8, A>::ZERO;
    let l =
        format::load_into::<S, G, IN, 8, 8, A, { format::MAX_SKILLS }>(&blob, &mut params).unwrap();
    assert_eq!(l.skills.len(), format::MAX_SKILLS);
    assert_eq!(l.skills.get(3).map(|s| s.start[133]), Some(0.03));
    assert_eq!(l.goal_space.project(&[1.0; S]), [1.0; G]);
}

/// The int8 form of `params(seed)`, calibrated on inputs around the sample's, and its blob.
fn int8_blob(seed: u64) -> (dcil_train::quant::Int8Actor, Vec<u8>) {
    let p = params(seed);
    let n = normalizer();
    let mut calib = Vec::new();
    for k in 0..200 {
        let x: [f32; IN] =
            std::array::from_fn(|i| GOLDEN_INPUT[i] + ((k * IN + i) as f32 * 0.37).sin());
        let mut z = [0.0; IN];
        n.normalize_into(&x, &mut z);
        calib.extend_from_slice(&z);
    }
    let q = dcil_train::quant::Int8Actor::calibrate(&flat_weights(&p), [IN, H1, H2, A], &calib);
    let mut m = meta(&p);
    let mut z = [0.0; IN];
    n.normalize_into(&GOLDEN_INPUT, &mut z);
    let mut pre = [0.0; A];
    q.forward(&z, &mut pre);
    let mut out = [0.0; A];
    bounds().squash(&pre, &mut out);
    m.golden_output = heapless::Vec::from_slice(&out).unwrap();
    let mut buf = vec![0u8; format::max_encoded_len(format::int8_section_words(&m.arch))];
    let len = format::encode_int8_into(&m, &q.blob_layers(), &mut buf).unwrap();
    buf.truncate(len);
    (q, buf)
}

#[test]
fn an_int8_blob_loads_and_acts_as_the_quantiser_computes() {
    let (q, blob) = int8_blob(42);
    let view = BlobView::parse(&blob).unwrap();
    assert_eq!(view.kind(), format::WeightKind::Int8);
    assert!(view.weights().is_none());
    assert_eq!(view.param_count(), Params::ZERO.iter().count());
    // 3 multipliers, scales and biases of 16 + 16 + 1 outputs, 5·16 + 16·16 + 16 weight bytes.
    assert_eq!(view.weight_count(), 3 + 2 * 33 + (80 + 256 + 16) / 4);
    assert!(blob.len() < sample_blob().len());
    let mut unused = Params::ZERO;
    let loaded: Loaded<'_> = format::load_into(&blob, &mut unused).unwrap();
    assert!(matches!(loaded.policy.actor(), dcil_core::Actor::Int8(_)));
    let words: Vec<f32> = view
        .weights_le()
        .chunks_exact(4)
        .map(|w| f32::from_le_bytes(w.try_into().unwrap()))
        .collect();
    let in_place: Loaded<'_> = format::load_in_place(&blob, &words).unwrap();
    let n = normalizer();
    let mut rng = <rand_xoshiro::Xoshiro128PlusPlus as rand_core::SeedableRng>::seed_from_u64(7);
    let mut differs = 0;
    let f32_params = dcil_tests::params(42);
    let f32_policy = Policy::new(n, f32_params.view(), bounds()).unwrap();
    for _ in 0..2000 {
        // Within the calibrated range (beyond it the input saturates at ±127 steps).
        let x: [f32; IN] = std::array::from_fn(|i| GOLDEN_INPUT[i] + uniform(&mut rng, 1.0));
        let mut z = [0.0; IN];
        n.normalize_into(&x, &mut z);
        let mut pre = [0.0; A];
        q.forward(&z, &mut pre);
        let mut want = [0.0; A];
        bounds().squash(&pre, &mut want);
        let got = act(&loaded.policy, &x);
        assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits), "input {x:?}");
        assert_eq!(
            act(&in_place.policy, &x).map(f32::to_bits),
            want.map(f32::to_bits)
        );
        let exact = act(&f32_policy, &x);
        assert!(
            (exact[0] - got[0]).abs() < 0.05,
            "{exact:?} vs {got:?} at {x:?}"
        );
        differs += usize::from(exact[0].to_bits() != got[0].to_bits());
    }
    assert!(
        differs > 1000,
        "int8 is not the f32 policy ({differs} of 2000 differ)"
    );
}

#[test]
fn int8_blobs_are_checked_as_f32_ones() {
    let (_, blob) = int8_blob(42);
    assert_eq!(load(&blob), Ok(()));
    // Any flipped bit is refused (CRC), every truncation too.
    for bit in (0..blob.len() * 8).step_by(7) {
        let mut b = blob.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        assert!(load(&b).is_err(), "bit {bit}");
    }
    for len in 0..blob.len() {
        assert!(load(&blob[..len]).is_err(), "length {len}");
    }
    // An unknown flag bit is refused.
    let mut b = blob.clone();
    b[6] = 3;
    assert_eq!(
        BlobView::parse(&sealed(b)).unwrap_err(),
        LoadError::ReservedFlags { found: 3 }
    );
    let view = BlobView::parse(&blob).unwrap();
    let at = view.weights_offset();
    // A zero input multiplier, a NaN scale, non-zero padding: each refused by name.
    let mut b = blob.clone();
    b[at..at + 4].copy_from_slice(&0.0f32.to_le_bytes());
    assert_eq!(
        load(&sealed(b)),
        Err(LoadError::InvalidValue {
            what: "int8 input multiplier (> 0)",
            index: 0
        })
    );
    let mut b = blob.clone();
    b[at + 12..at + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(
        load(&sealed(b)),
        Err(LoadError::NonFinite {
            what: "int8 scales and biases",
            index: 3
        })
    );
    // The f32 flag on int8 bytes: the section's length is wrong for f32 weights.
    let mut b = blob.clone();
    b[6] = 0;
    assert!(matches!(
        load(&sealed(b)),
        Err(LoadError::ShapeMismatch {
            what: "weight count",
            ..
        })
    ));
    // Changed weight bytes are caught by the golden vector once the CRC is mended: here the
    // output row's 16 (a hidden unit that is 0 at the golden input would hide one).
    let w3 = at + 4 * (3 + 2 * 33) + 80 + 256;
    let mut b = blob.clone();
    for v in &mut b[w3..w3 + 16] {
        *v = v.wrapping_add(60);
    }
    assert!(matches!(
        load(&sealed(b)),
        Err(LoadError::GoldenMismatch { .. })
    ));
}

/// `b` with its CRC re-computed.
fn sealed(mut b: Vec<u8>) -> Vec<u8> {
    reseal(&mut b);
    b
}

#[test]
fn an_int8_encoder_given_sizes_no_buffer_holds_refuses_them() {
    // The widest layers the format allows: the section's size saturates, nothing wraps.
    let (_, blob) = int8_blob(42);
    let mut m = BlobView::parse(&blob).unwrap().meta().to_meta().unwrap();
    m.arch.hidden = [u16::MAX, u16::MAX];
    let words = format::int8_section_words(&m.arch);
    assert!(words > 1 << 30);
    assert!(format::max_encoded_len(usize::MAX) == usize::MAX);
    let (q, _) = int8_blob(42);
    let mut out = vec![0u8; 1 << 12];
    assert!(format::encode_int8_into(&m, &q.blob_layers(), &mut out).is_err());
}
