//! The reader on small inputs: what is accepted, and where errors point.

use std::io::Read;
use std::path::Path;

use neck_io::read::{CsvReader, Missing, ReadOptions};
use neck_io::{ErrorKind, StreamReader};

fn reader(text: &str, delimiter: u8) -> Result<CsvReader, neck_io::DataError> {
    let r: Box<dyn Read> = Box::new(std::io::Cursor::new(text.as_bytes().to_vec()));
    CsvReader::from_reader(Path::new("f.csv"), r, &ReadOptions { delimiter })
}

/// Every row as (line, numbers of the named columns).
fn rows(text: &str, delimiter: u8, cols: &[&str]) -> Result<Vec<(usize, Vec<f64>)>, String> {
    let mut r = reader(text, delimiter).map_err(|e| e.to_string())?;
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| r.require(c))
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    while let Some(row) = r.next_row().map_err(|e| e.to_string())? {
        let v = idx
            .iter()
            .map(|&i| row.number(i, Missing::NaN))
            .collect::<Result<_, _>>()
            .map_err(|e| e.to_string())?;
        out.push((row.line(), v));
    }
    Ok(out)
}

#[test]
fn bom_crlf_comments_blank_lines_and_quotes() {
    let text = "\u{feff}# exported\r\n a , \"b\" ,c\r\n\r\n1, 2 ,\"x, y\"\r\n# note\r\n3,4,z";
    let got = rows(text, b',', &["a", "b"]).unwrap();
    assert_eq!(got, vec![(4, vec![1.0, 2.0]), (6, vec![3.0, 4.0])]);
}

#[test]
fn missing_cells_are_nan_only_when_asked() {
    let mut r = reader("a,b\n,NA\n", b',').unwrap();
    let row = r.next_row().unwrap().unwrap();
    assert!(row.number(0, Missing::NaN).unwrap().is_nan());
    assert!(row.number(1, Missing::NaN).unwrap().is_nan());
    let e = row.number(1, Missing::Error).unwrap_err();
    assert_eq!(e.row, Some(2));
    assert_eq!(e.column.as_deref(), Some("b"));
    assert!(e.to_string().contains("NA cell: expected a number"), "{e}");
}

#[test]
fn another_separator_gets_a_hint() {
    let e = rows("a;b\n1,5;2,5\n", b',', &["a"]).unwrap_err();
    assert!(
        e.contains("missing required column") && e.contains("--delimiter ';'"),
        "{e}"
    );
    let e = rows("a\tb\n1\t2\n", b',', &["a"]).unwrap_err();
    assert!(e.contains("--delimiter tab"), "{e}");
    let e = rows("a;b\n1,5;2\n", b';', &["a", "b"]).unwrap_err();
    assert!(
        e.contains("row 2, column a: not a number: \"1,5\" (a decimal comma?"),
        "{e}"
    );
    assert_eq!(
        rows("a;b\n1.5;2\n", b';', &["a", "b"]).unwrap(),
        vec![(2, vec![1.5, 2.0])]
    );
}

#[test]
fn ragged_and_truncated_rows() {
    let e = rows("a,b,c\n1,2,3\n4,5\n6,7,8\n", b',', &["a"]).unwrap_err();
    assert_eq!(e, "f.csv: row 3: has 2 cells, the header has 3");
    let e = rows("a,b,c\n1,2,3\n4,5", b',', &["a"]).unwrap_err();
    assert!(
        e.contains("row 3: has 2 cells") && e.contains("truncated"),
        "{e}"
    );
}

#[test]
fn streams_read_f32_and_time_must_be_finite() {
    let dir = std::env::temp_dir().join(format!("neck-io-read-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("s.csv");
    std::fs::write(
        &p,
        "l8,l7,l6,l5,l4,l3,l2,l1,t,extra\n8,7,6,5,4,NA,,0.1,0.5,q\n1,1,1,1,1,1,1,1,inf,q\n",
    )
    .unwrap();
    let mut s = StreamReader::open(&p, &ReadOptions::default()).unwrap();
    let mut r = [0f32; 8];
    assert_eq!(s.next_row(&mut r).unwrap(), Some(Some(0.5)));
    assert_eq!(r[0], 0.1f32);
    assert!(r[1].is_nan() && r[2].is_nan());
    assert_eq!(r[7], 8.0);
    let e = s.next_row(&mut r).unwrap_err();
    assert_eq!((e.row, e.column.as_deref()), (Some(3), Some("t")));
    std::fs::write(&p, "# nothing\n\n").unwrap();
    let e = StreamReader::open(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e.kind, ErrorKind::Empty { .. }));
    assert!(
        e.to_string()
            .ends_with("empty file: expected a header row with l1..l8"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn delimiter_option_values() {
    use neck_io::read::parse_delimiter;
    assert_eq!(parse_delimiter(";"), Ok(b';'));
    assert_eq!(parse_delimiter("tab"), Ok(b'\t'));
    assert_eq!(parse_delimiter("\\t"), Ok(b'\t'));
    for bad in ["", ";;", "\"", "#", " ", "é"] {
        let e = parse_delimiter(bad).unwrap_err();
        assert!(
            e.to_string().contains("one ASCII character"),
            "{bad:?}: {e}"
        );
    }
}
