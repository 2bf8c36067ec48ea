//! Staged outputs: nothing in place before the commit, the old files kept on a failure.

use super::*;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fs-staged-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn nothing_is_in_place_before_commit_and_a_failure_leaves_the_old_files() {
    let d = dir("fail");
    std::fs::write(d.join("a.csv"), "old\n").unwrap();
    let mut s = Staged::default();
    s.text(&d.join("a.csv"), "new\n").unwrap();
    s.text(&d.join("b.md"), "b\n").unwrap();
    let e = s
        .figure(&d.join("fig.png"), |tmp| {
            std::fs::write(tmp, "half a PNG").unwrap();
            Err(SimError::plot(&d.join("fig.png"), &"backend failed"))
        })
        .unwrap_err();
    assert!(e.to_string().contains("fig.png: cannot draw plot"), "{e}");
    drop(s);
    assert_eq!(names(&d), ["a.csv"]);
    assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "old\n");
}

#[test]
fn commit_puts_every_file_in_place() {
    let d = dir("ok");
    std::fs::write(d.join("a.csv"), "old\n").unwrap();
    let mut s = Staged::default();
    s.text(&d.join("a.csv"), "new\n").unwrap();
    s.figure(&d.join("fig.svg"), |tmp| {
        std::fs::write(tmp, "<svg/>").map_err(|e| SimError::plot(tmp, &e))
    })
    .unwrap();
    assert_eq!(names(&d).len(), 3, "{:?}", names(&d));
    let files = s.commit().unwrap();
    assert_eq!(files, [d.join("a.csv"), d.join("fig.svg")]);
    assert_eq!(names(&d), ["a.csv", "fig.svg"]);
    assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "new\n");
}
