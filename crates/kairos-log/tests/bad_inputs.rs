//! Bad files to `LogFile::open` and `recover`, bad calls to the writer: clear errors naming
//! the file, nothing created.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{create, tmp_dir, write_finished};
use kairos_log::{
    ArmCommand, ArmState, CreateError, LogFile, LogOptions, OpenError, RecoverError, RunLog,
    SceneInfo, WriteError, recover,
};

struct Case {
    name: &'static str,
    path: PathBuf,
    expect: fn(&OpenError) -> bool,
    words: &'static str,
}

fn cases(dir: &Path) -> Vec<Case> {
    let real = dir.join("real.mcap");
    write_finished(&real, &LogOptions::default(), 50);
    let bytes = std::fs::read(&real).unwrap();

    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let random = dir.join("random.mcap");
    // A fixed xorshift stream: "random" bytes, the same every run.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let noise: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    std::fs::write(&random, &noise).unwrap();
    let five = dir.join("five.mcap");
    std::fs::write(&five, &bytes[..5]).unwrap();
    let twelve = dir.join("twelve.mcap");
    std::fs::write(&twelve, &bytes[..12]).unwrap();
    let text = dir.join("text.mcap");
    std::fs::write(&text, b"hello, not mcap\n").unwrap();
    let subdir = dir.join("a-directory.mcap");
    std::fs::create_dir_all(&subdir).unwrap();

    vec![
        Case {
            name: "missing",
            path: dir.join("does-not-exist.mcap"),
            expect: |e| matches!(e, OpenError::Io(_)),
            words: "open",
        },
        Case {
            name: "directory",
            path: subdir,
            expect: |e| matches!(e, OpenError::IsDirectory { .. }),
            words: "is a directory",
        },
        Case {
            name: "empty",
            path: empty,
            expect: |e| matches!(e, OpenError::Empty { .. }),
            words: "empty file",
        },
        Case {
            name: "random bytes",
            path: random,
            expect: |e| matches!(e, OpenError::NotMcap { .. }),
            words: "not an MCAP file",
        },
        Case {
            name: "text",
            path: text,
            expect: |e| matches!(e, OpenError::NotMcap { .. }),
            words: "bad magic",
        },
        Case {
            name: "first 5 bytes",
            path: five,
            expect: |e| matches!(e, OpenError::TruncatedHeader { len: 5, .. }),
            words: "truncated in the MCAP header",
        },
        Case {
            name: "first 12 bytes",
            path: twelve,
            expect: |e| matches!(e, OpenError::TruncatedHeader { len: 12, .. }),
            words: "truncated in the MCAP header",
        },
    ]
}

#[test]
fn open_refuses_bad_files_naming_them() {
    let dir = tmp_dir("bad-open");
    for c in cases(&dir) {
        let e = LogFile::open(&c.path).unwrap_err();
        let msg = e.to_string();
        assert!((c.expect)(&e), "{}: unexpected {e:?}", c.name);
        assert!(msg.contains(c.path.to_str().unwrap()), "{}: {msg}", c.name);
        assert!(msg.contains(c.words), "{}: {msg}", c.name);
        assert_eq!(e.path(), c.path);
    }
}

#[test]
fn recover_refuses_bad_files_and_creates_nothing() {
    let dir = tmp_dir("bad-recover");
    for c in cases(&dir) {
        let out = dir.join(format!("out-{}.mcap", c.name.replace(' ', "-")));
        let e = recover(&c.path, &out).unwrap_err();
        assert!(e.is_input_error(), "{}: {e:?}", c.name);
        let RecoverError::Input(input) = &e else {
            panic!("{}: unexpected {e:?}", c.name);
        };
        assert!((c.expect)(input), "{}: unexpected {e:?}", c.name);
        assert!(e.to_string().contains(c.path.to_str().unwrap()));
        assert!(!out.exists(), "{}: output created", c.name);
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("out-") || n.contains(".recover-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn recover_refuses_to_overwrite_its_input() {
    let dir = tmp_dir("same-file");
    let path = dir.join("run.mcap");
    write_finished(&path, &LogOptions::default(), 50);
    let before = std::fs::read(&path).unwrap();
    let e = recover(&path, &path).unwrap_err();
    assert!(matches!(e, RecoverError::SameFile { .. }), "{e:?}");
    assert!(e.is_input_error());
    let e = recover(&path, &dir.join(".").join("run.mcap")).unwrap_err();
    assert!(matches!(e, RecoverError::SameFile { .. }), "{e:?}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let e = recover(&path, &dir).unwrap_err();
    assert!(matches!(e, RecoverError::OutputIsDirectory { .. }), "{e:?}");
    assert!(e.is_input_error());
    assert!(e.to_string().contains("is a directory"), "{e}");
}

#[test]
fn recover_tells_an_unwritable_output_from_a_bad_input() {
    let dir = tmp_dir("unwritable-output");
    let path = dir.join("run.mcap");
    write_finished(&path, &LogOptions::default(), 50);
    // A regular file as the output's parent stops root too (a read-only directory does not).
    let file = dir.join("a-file");
    std::fs::write(&file, b"").unwrap();
    let out = file.join("out.mcap");
    let e = recover(&path, &out).unwrap_err();
    assert!(matches!(e, RecoverError::Write(_)), "{e:?}");
    assert!(!e.is_input_error(), "{e:?}");
    assert_eq!(e.path(), file);
    assert!(e.to_string().contains("create directory"), "{e}");
    assert!(!out.exists());
}

#[test]
fn writer_refuses_bad_options_before_creating_anything() {
    let dir = tmp_dir("bad-options");
    let path = dir.join("run.mcap");
    let bad = [
        LogOptions {
            flush_interval: 0.0,
            ..LogOptions::default()
        },
        LogOptions {
            scene_rate: f64::NAN,
            ..LogOptions::default()
        },
        LogOptions {
            clearance_rate: -1.0,
            ..LogOptions::default()
        },
        LogOptions {
            compression_level: 23,
            ..LogOptions::default()
        },
    ];
    for o in bad {
        let e = RunLog::create(
            &path,
            &o,
            &BTreeMap::new(),
            &[],
            SceneInfo::default(),
            &common::arm_names(),
        )
        .unwrap_err();
        assert!(matches!(e, CreateError::InvalidOption { .. }), "{e:?}");
        assert!(e.to_string().contains("run.mcap"), "{e}");
    }
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    for arms in [names(&["a", "a"]), names(&["a/b"]), names(&[""])] {
        let e = RunLog::create(
            &path,
            &LogOptions::default(),
            &BTreeMap::new(),
            &[],
            SceneInfo::default(),
            &arms,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                CreateError::BadArmName { .. } | CreateError::DuplicateArm { .. }
            ),
            "{e:?}"
        );
    }
    // Scene arms that are not the logged arms.
    let e = RunLog::create(
        &path,
        &LogOptions::default(),
        &BTreeMap::new(),
        &[],
        common::scene_info(),
        &names(&["right", "left"]),
    )
    .unwrap_err();
    assert!(matches!(e, CreateError::SceneArms { .. }), "{e:?}");
    assert!(e.to_string().contains("scene arms"), "{e}");
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none());
    let e = RunLog::create(
        &dir,
        &LogOptions::default(),
        &BTreeMap::new(),
        &[],
        SceneInfo::default(),
        &[],
    )
    .unwrap_err();
    assert!(matches!(e, CreateError::IsDirectory { .. }), "{e:?}");
}

#[test]
fn writer_refuses_bad_records_and_stays_usable() {
    let dir = tmp_dir("bad-records");
    let path = dir.join("run.mcap");
    let mut log = create(&path, &LogOptions::default());
    let state = ArmState {
        t: 0.0,
        tick: 0,
        q: vec![0.0, f64::NAN, 0.0],
        qd: vec![0.0; 3],
        x: [0.0, 0.0],
        xd: [0.0, 0.0],
        goal: None,
        error: None,
    };
    let e = log.arm_state(0, &state).unwrap_err();
    match &e {
        WriteError::NonFinite { field, topic, .. } => {
            assert_eq!(field, "q[1]");
            assert_eq!(topic, "/arm/left/state");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("run.mcap.partial"), "{e}");
    let cmd = |t: f64| ArmCommand {
        t,
        tick: 0,
        tau: vec![0.0],
    };
    assert!(matches!(
        log.arm_command(2, &cmd(0.0)),
        Err(WriteError::UnknownArm {
            arm: 2,
            arms: 2,
            ..
        })
    ));
    for t in [-1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            log.arm_command(0, &cmd(t)),
            Err(WriteError::BadTime { .. })
        ));
    }
    assert!(
        log.scene(0.0, 0, &[vec![[0.0, 0.0]]]).is_err(),
        "1 point list for 2 arms"
    );
    assert!(log.scene(0.0, 0, &[vec![[0.0, f64::NAN]], vec![]]).is_err());
    log.arm_command(0, &cmd(0.0)).unwrap();
    log.scene(0.0, 0, &[vec![[0.0, 0.0]], vec![[1.0, 0.0]]])
        .unwrap();
    let final_path = log.finish(&BTreeMap::new()).unwrap();
    let log = LogFile::open(&final_path).unwrap();
    assert_eq!(log.info().messages, 2);
}
