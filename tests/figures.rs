//! The figures the README and docs/ show (`docs/figures/*.png`) are made by the command line from
//! data in the repository, and this test is their recipe: it re-makes each one into a scratch
//! folder, checks it as a journal would take it (300 dpi, a column wide, short tick labels) and
//! compares its pixels with the committed file. Every image a Markdown file shows must have a
//! recipe here, and every recipe's figure must be shown.
//!
//! To re-make the committed figures (after a change to the plots or to their data):
//!
//! ```sh
//! FLEXLINK_WRITE_FIGURES=1 cargo test --release --test figures
//! ```

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

/// One committed figure: its file in `docs/figures/`, and the commands that make it, in order, with
/// `{out}` the figure and `{tmp}` a scratch folder.
struct Recipe {
    figure: &'static str,
    commands: &'static [&'static [&'static str]],
}

const RECIPES: &[Recipe] = &[
    // The paper's intelligent experiment as it ran on the rig against the authors' log.
    Recipe {
        figure: "paper-as-run-intelligent.png",
        commands: &[
            &["run", "scenarios/paper-as-run-intelligent.toml", "--out", "{tmp}/simulated.mcap", "--quiet"],
            &[
                "compare",
                "{tmp}/simulated.mcap",
                "data/paper-logs/results_int.txt",
                "--span",
                "4..10",
                "--out",
                "{out}",
            ],
        ],
    },
    // The command's chatter of the heavy-hub rig against the intelligent log, with their spectra.
    Recipe {
        figure: "rig-chatter-heavy-hub.png",
        commands: &[
            &["run", "scenarios/paper-as-run-intelligent-heavy-hub.toml", "--out", "{tmp}/heavy-hub.mcap", "--quiet"],
            &[
                "compare",
                "{tmp}/heavy-hub.mcap",
                "data/paper-logs/results_int.txt",
                "--span",
                "4..10",
                "--out",
                "{out}",
            ],
        ],
    },
    // The same for the two-inertia rig's light hub.
    Recipe {
        figure: "rig-chatter-two-inertia.png",
        commands: &[
            &[
                "run",
                "scenarios/paper-as-run-intelligent-two-inertia.toml",
                "--out",
                "{tmp}/two-inertia.mcap",
                "--quiet",
            ],
            &[
                "compare",
                "{tmp}/two-inertia.mcap",
                "data/paper-logs/results_int.txt",
                "--span",
                "4..10",
                "--out",
                "{out}",
            ],
        ],
    },
    // The loop broken at the command for the light and the heavy hub, the log's chatter marked.
    Recipe {
        figure: "rig-loop-bode.png",
        commands: &[&[
            "bode",
            "scenarios/paper-as-run-intelligent-two-inertia.toml",
            "scenarios/paper-as-run-intelligent-heavy-hub.toml",
            "--mark",
            "13.11=log 13.1 Hz",
            "--out",
            "{out}",
        ]],
    },
    // How many elements matter: the elements study's table (docs/figures/elements-study.csv, made
    // by the sweep docs/studies.md gives).
    Recipe {
        figure: "elements-study.png",
        commands: &[&["plot", "docs/figures/elements-study.csv", "--out", "{out}"]],
    },
    // The Monte Carlo of the intelligent experiment (docs/figures/monte-carlo-as-run-intelligent.csv,
    // made by the sweep docs/paper-experiment.md gives) with the logged ITAE marked.
    Recipe {
        figure: "monte-carlo-as-run-intelligent.png",
        commands: &[&[
            "plot",
            "docs/figures/monte-carlo-as-run-intelligent.csv",
            "--histogram",
            "itae_measured",
            "--mark",
            "3.441=logged",
            "--out",
            "{out}",
        ]],
    },
];

/// The `docs/figures/` images that the README and the files in docs/ show (`![..](path)`).
fn shown_figures(root: &Path) -> BTreeSet<String> {
    let mut files = vec![root.join("README.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            files.push(p);
        }
    }
    let mut out = BTreeSet::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for (i, _) in text.match_indices("![") {
            // An image is `![alt](target)` on one line, the target right after the alt's `]`
            // (`#![no_std]` in prose is none).
            let rest = &text[i..];
            let rest = &rest[..rest.find('\n').unwrap_or(rest.len())];
            let Some(open) = rest.find(']') else { continue };
            if !rest[open..].starts_with("](") {
                continue;
            }
            let Some(close) = rest[open..].find(')') else { continue };
            let target = &rest[open + 2..open + close];
            let name = target.rsplit('/').next().unwrap();
            assert!(target.contains("figures/"), "{}: image {target} is not in docs/figures/", f.display());
            out.insert(name.to_string());
        }
    }
    out
}

fn make(recipe: &Recipe, out: &Path, tmp: &Path) {
    let root = common::root();
    for args in recipe.commands {
        let args: Vec<String> = args
            .iter()
            .map(|a| a.replace("{out}", &out.display().to_string()).replace("{tmp}", &tmp.display().to_string()))
            .collect();
        let o = Command::new(env!("CARGO_BIN_EXE_flexlink"))
            .args(&args)
            .arg("--force")
            .current_dir(&root)
            .output()
            .unwrap();
        assert!(o.status.success(), "flexlink {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr));
    }
}

/// The PNG's size, resolution and RGB pixels.
fn decode(path: &Path) -> (u32, u32, png::PixelDimensions, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let dims = reader.info().pixel_dims.unwrap_or_else(|| panic!("{}: no resolution", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    buf.truncate(frame.buffer_size());
    (frame.width, frame.height, dims, buf)
}

#[test]
fn the_committed_figures_are_what_their_recipes_make() {
    let root = common::root();
    let dir = root.join("docs/figures");
    let recipes: BTreeSet<String> = RECIPES.iter().map(|r| r.figure.to_string()).collect();
    assert_eq!(shown_figures(&root), recipes, "the figures shown and the figures with a recipe differ");
    let write = std::env::var_os("FLEXLINK_WRITE_FIGURES").is_some();
    for r in RECIPES {
        let (_scratch, tmp) = common::scratch("figures");
        let fresh = tmp.join(r.figure);
        make(r, &fresh, &tmp);
        let (w, h, dims, pixels) = decode(&fresh);
        // 300 dpi, one column (8.5 cm) or two (17 cm) wide.
        assert_eq!((dims.xppu, dims.unit), (11811, png::Unit::Meter), "{}", r.figure);
        assert!(w == 1004 || w == 2008, "{}: {w} px wide", r.figure);
        let committed: PathBuf = dir.join(r.figure);
        if write {
            std::fs::copy(&fresh, &committed).unwrap();
            continue;
        }
        let (cw, ch, _, old) = decode(&committed);
        assert_eq!((cw, ch), (w, h), "{}: size changed; re-make it (see this file's head)", r.figure);
        // Pixel for pixel, allowing anti-aliasing to differ in a few (another CPU's rounding).
        let differ = pixels
            .chunks(3)
            .zip(old.chunks(3))
            .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| x.abs_diff(*y) > 8))
            .count();
        let share = differ as f64 / f64::from(w * h);
        assert!(
            share < 1e-3,
            "{}: {:.3}% of the pixels differ; re-make it (see this file's head)",
            r.figure,
            100.0 * share
        );
    }
}
