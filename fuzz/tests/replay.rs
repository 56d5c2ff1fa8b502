//! Every committed input through its target's body: the seed corpora (`corpus/TARGET/`) and
//! the crashes found and fixed since (`regressions/TARGET/`). `scripts/fuzz` runs this first,
//! so a fixed crash that comes back fails before any fuzzing starts.

use std::path::Path;

#[test]
fn every_committed_input_passes_its_target() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, body) in firetrack_fuzz::TARGETS {
        let mut seeds = 0;
        for dir in ["corpus", "regressions"] {
            let Ok(entries) = std::fs::read_dir(root.join(dir).join(name)) else { continue };
            let mut paths: Vec<_> = entries.map(|e| e.expect("a directory entry").path()).collect();
            paths.sort();
            for path in paths {
                let data = std::fs::read(&path).expect("a readable input");
                println!("{}", path.display());
                body(&data);
                seeds += usize::from(dir == "corpus");
            }
        }
        assert!(seeds > 0, "target {name} has no seed in corpus/{name}/");
    }
}
