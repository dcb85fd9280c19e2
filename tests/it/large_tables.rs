//! A DP result whose Q-tables are larger than results.json keeps inline: the tables go
//! to `tables/<experiment>-c<N>-q.npy`, results.json stays small and names them by shape
//! and digest, `rlsuite report` reads them back, and a sidecar that is not the one
//! rlsuite wrote is refused, without deleting anything.

use crate::common::rlsuite;
use std::path::Path;

/// A `side x side` open grid (4 actions a state): `side = 200` gives 160 000 Q-values.
fn suite(side: usize) -> String {
    let mut rows = Vec::new();
    for r in 0..side {
        let mut row = vec!['.'; side];
        if r == 0 {
            row[0] = 'S';
        }
        if r == side - 1 {
            row[side - 1] = 'G';
        }
        rows.push(format!(
            "      - \"{}\"",
            row.into_iter().collect::<String>()
        ));
    }
    format!(
        "name: big\nseed: 3\nenvironments:\n  open:\n    kind: grid_map\n    rows:\n{}\n    step_reward: -1\n    goal_reward: 0\nexperiments:\n  - id: dp\n    environment: open\n    algorithm: {{ kind: q_value_iteration, gamma: 0.99, snapshots: [1], max_sweeps: 600 }}\n",
        rows.join("\n")
    )
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

fn npy_values(bytes: &[u8]) -> (String, Vec<f64>) {
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = String::from_utf8(bytes[10..10 + hlen].to_vec()).unwrap();
    assert_eq!((10 + hlen) % 64, 0, "the data is 64-byte aligned");
    let v = bytes[10 + hlen..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    (header, v)
}

#[test]
fn large_tables_go_to_a_sidecar_that_report_reads_back_and_checks() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("big.yaml"), suite(200)).unwrap();
    let o = rlsuite(d.path(), &["run", "big.yaml", "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.path().join("out");
    let size = std::fs::metadata(out.join("results.json")).unwrap().len();
    assert!(size < 200_000, "results.json has {size} bytes");
    let r = json(&out.join("results.json"));
    let dp = &r["experiments"][0]["configs"][0]["dp"];
    assert_eq!(dp["snapshots"], serde_json::json!([]));
    assert_eq!(dp["greedy"], serde_json::json!([]));
    assert!(dp["layout"].is_null());
    let t = &dp["tables"];
    assert_eq!(t["file"], "tables/dp-c1-q.npy");
    let sweeps = dp["sweeps"].as_u64().unwrap();
    assert_eq!(t["sweeps"], serde_json::json!([1, sweeps]));
    assert_eq!(t["shape"], serde_json::json!([2, 40_000, 4]));
    let bytes = std::fs::read(out.join("tables/dp-c1-q.npy")).unwrap();
    assert_eq!(
        t["sha256"].as_str().unwrap(),
        rlsuite::suite::seed::sha256_hex(&bytes)
    );
    let (header, v) = npy_values(&bytes);
    assert!(header.contains("'descr': '<f8', 'fortran_order': False, 'shape': (2, 40000, 4)"));
    assert_eq!(v.len(), 2 * 40_000 * 4);
    // The final table holds the start state's values among its rows.
    let q_start = crate::common::floats(&dp["q_start"]);
    assert!(
        v[40_000 * 4..]
            .chunks_exact(4)
            .any(|row| row == q_start.as_slice())
    );
    // After one sweep every non-goal value is the step reward at best.
    assert!(v[..4].iter().all(|&q| q == -1.0), "{:?}", &v[..4]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("are in `tables/dp-c1-q.npy`"), "{md}");

    // `report` rewrites everything from results.json and the sidecar, byte for byte.
    let before = crate::common::outputs(&out);
    let o = rlsuite(d.path(), &["report", "out"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(before, crate::common::outputs(&out));

    // Sidecars rlsuite did not write are refused, located, and nothing is deleted.
    let npy = out.join("tables/dp-c1-q.npy");
    let mut flipped = bytes.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 1;
    let truncated = bytes[..bytes.len() - 8].to_vec();
    type Spoil<'a> = Box<dyn Fn() + 'a>;
    let cases: Vec<(&str, Spoil)> = vec![
        (
            "does not match its SHA-256",
            Box::new(|| std::fs::write(&npy, &flipped).unwrap()),
        ),
        (
            "its shape implies",
            Box::new(|| std::fs::write(&npy, &truncated).unwrap()),
        ),
        // The output folder's guard refuses a link before the sidecar is read.
        (
            "rlsuite did not write it (or it is a symlink",
            Box::new(|| {
                std::fs::remove_file(&npy).unwrap();
                std::fs::write(out.join("elsewhere.npy"), &bytes).unwrap();
                std::os::unix::fs::symlink(out.join("elsewhere.npy"), &npy).unwrap();
            }),
        ),
    ];
    for (expected, spoil) in cases {
        std::fs::write(&npy, &bytes).ok();
        let _ = std::fs::remove_file(&npy);
        std::fs::write(&npy, &bytes).unwrap();
        spoil();
        let kept = std::fs::symlink_metadata(&npy).unwrap().len();
        // Without --force the output folder's own guard refuses to replace a changed
        // file; with it, the sidecar's checks still refuse to read one.
        let o = rlsuite(d.path(), &["report", "out"]);
        assert_eq!(o.status.code(), Some(2), "{expected}");
        let o = rlsuite(d.path(), &["report", "out", "--force"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{expected}: {err}");
        assert!(err.contains(expected), "{expected}: {err}");
        if !expected.contains("symlink") {
            assert!(err.contains("experiments[0].configs[0].dp.tables"), "{err}");
        }
        assert_eq!(std::fs::symlink_metadata(&npy).unwrap().len(), kept, "kept");
    }
    // A results.json naming another file.
    let _ = std::fs::remove_file(&npy);
    std::fs::write(&npy, &bytes).unwrap();
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    std::fs::write(
        out.join("results.json"),
        text.replace("tables/dp-c1-q.npy", "tables/../../x.npy"),
    )
    .unwrap();
    let o = rlsuite(d.path(), &["report", "out", "--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("expected the file `tables/dp-c1-q.npy`"),
        "{err}"
    );
    // A shape implying a huge file is refused before anything is read or allocated.
    std::fs::write(
        out.join("results.json"),
        text.replace("\"shape\": [2, 40000, 4]", "\"shape\": [2, 1000000000, 4]"),
    )
    .unwrap();
    let o = rlsuite(d.path(), &["report", "out", "--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("a table file may have"), "{err}");
}

#[test]
fn tables_up_to_the_inline_limit_stay_in_results_json() {
    let d = tempfile::tempdir().unwrap();
    // 100 x 100 x 4 = 40 000 Q-values: inline.
    std::fs::write(d.path().join("big.yaml"), suite(100)).unwrap();
    let o = rlsuite(d.path(), &["run", "big.yaml", "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = json(&d.path().join("out/results.json"));
    let dp = &r["experiments"][0]["configs"][0]["dp"];
    assert!(dp.get("tables").is_none());
    assert_eq!(dp["snapshots"].as_array().unwrap().len(), 2);
    assert_eq!(dp["greedy"].as_array().unwrap().len(), 10_000);
    assert!(!d.path().join("out/tables").exists());
}
