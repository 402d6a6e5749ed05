//! `cosim reproduce all --quick`: every paper's experiment set runs
//! shortened and its claims are evaluated with the numbers behind them.

use cosim_tests::*;

#[test]
fn every_paper_is_reproduced_and_its_claims_evaluated() {
    let dir = scratch("repro");
    let o = cosim().args(["reproduce", "all", "--quick", "--json", "--out"]).arg(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let papers = r.as_array().unwrap();
    assert_eq!(papers.len(), 5);
    // Claims that hold for this reconstruction (in the full and the quick
    // runs), by the start of their text: a regression here is a real change
    // of behaviour, and reordering or rewording the claims cannot move it.
    let must_hold: [(&str, &[&str]); 5] = [
        (
            "000",
            &[
                "FNN-PPCM keeps every joint error inside its prescribed bounds",
                "FNN-PPCM has a lower RMSE than SMC on every joint",
                "TSMC and FTSMC have a lower RMSE than SMC on every joint",
                "For FNN-PPCM, E2 < E1 < E3",
                "FNN-PPCM significantly reduces chattering",
            ],
        ),
        (
            "001",
            &[
                "Group 1 converges within its predefined time",
                "Group 2 converges within 6 s",
                "A shorter predefined time gives faster convergence",
                "Steady accuracy of Group 1 at the mrad level",
                "Group 1 is more accurate than Group 4",
            ],
        ),
        (
            "002",
            &[
                "All closed-loop signals stay bounded",
                "The tracking error converges",
                "The WNN learns the dynamics",
                "No prior bound is needed",
                "Robust to an unknown payload change",
            ],
        ),
        (
            "003",
            &[
                "S1: CAFNTSMFTC outperforms ANFTSMC",
                "S2: with actuator faults CAFNTSMFTC has the smallest overall tracking error",
                "S2: ranking CTC > ANFTSMC > Li > CAFNTSMFTC",
                "S3: the convergence time is the same for the three initial states",
            ],
        ),
        ("004", &["Joint 2 carries the largest torque", "The observer's velocity estimate matches the true velocity"]),
    ];
    for (p, (id, names)) in papers.iter().zip(must_hold) {
        assert_eq!(p["id"], id);
        let claims = p["claims"].as_array().unwrap();
        assert!(claims.len() >= 5, "paper {id}: {} claims", claims.len());
        for c in claims {
            assert!(!c["measured"].as_str().unwrap().is_empty(), "paper {id}: a claim without its number");
        }
        for name in names {
            let found: Vec<_> = claims.iter().filter(|c| c["text"].as_str().unwrap().starts_with(name)).collect();
            assert_eq!(found.len(), 1, "paper {id}: claim {name:?} found {} times", found.len());
            assert_eq!(found[0]["pass"], true, "paper {id}: {} — {}", found[0]["text"], found[0]["measured"]);
        }
        assert!(!p["table"].as_str().unwrap().is_empty());
        assert!(!p["deviations"].as_array().unwrap().is_empty());
    }
    let md = std::fs::read_to_string(dir.join("REPRODUCTION.md")).unwrap();
    assert!(md.starts_with("# Reproduction") && md.contains("cosim reproduce all --quick"));
    assert_eq!(
        md.matches("**PASS**").count() + md.matches("**FAIL**").count(),
        papers.iter().map(|p| p["claims"].as_array().unwrap().len()).sum::<usize>()
    );
    for sub in ["000-fnn-ppcm/comparison.html", "003-cafntsm-ftc/comparison-s2.html", "004-mfat/omfat/report.html"] {
        let html = std::fs::read_to_string(dir.join(sub)).unwrap();
        assert!(html.matches("class=\"fig\"").count() >= 3, "{sub} has no figures");
    }
}

/// `--out DIR` writes only under DIR; the working directory's
/// REPRODUCTION.md is written only with `--update FILE`, naming DIR
/// relative to FILE.
#[test]
fn reproduce_writes_only_under_out_unless_asked_to_update() {
    let cwd = scratch("repro-cwd");
    let o = cosim().current_dir(&cwd).args(["reproduce", "000", "--quick", "--out", "sub/dir"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let top: Vec<_> = std::fs::read_dir(&cwd).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(top, ["sub"], "reproduce wrote outside --out");
    assert!(cwd.join("sub/dir/REPRODUCTION.md").is_file());

    let abs = cwd.join("abs");
    let o =
        cosim().current_dir(&cwd).args(["reproduce", "000", "--quick", "--update", "REPRODUCTION.md", "--out"]).arg(&abs).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(cwd.join("REPRODUCTION.md")).unwrap();
    assert!(md.contains("Figures: `abs/<paper>/"), "{}", &md[..400]);
    assert!(!md.contains(&*cwd.to_string_lossy()), "the absolute path leaked into REPRODUCTION.md");
    let own = std::fs::read_to_string(abs.join("REPRODUCTION.md")).unwrap();
    assert!(own.contains(&*abs.to_string_lossy()), "DIR's own copy names DIR as given");
}
