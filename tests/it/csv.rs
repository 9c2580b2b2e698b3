//! CSV reading: delimiters, quoting, blank lines, CRLF, units, and errors that name the file,
//! line and column.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::io::{parse_csv, AngleUnit, CsvOptions};
use cascal::Error;

fn opts() -> CsvOptions {
    CsvOptions::default()
}

#[test]
fn reads_comma_semicolon_tab_quotes_blank_lines_and_crlf() {
    for text in [
        "ptb_z,theo_z\n0.1,0.2\n0.3,0.4\n",
        "ptb_z;theo_z\r\n0.1;0.2\r\n\r\n0.3;0.4\r\n",
        "ptb_z\ttheo_z\n0.1\t0.2\n\n\n0.3\t0.4",
        "\u{feff}\"ptb_z\",\"theo_z\"\n\"0.1\", 0.2\n  0.3 ,\"0.4\"\n",
    ] {
        let t = parse_csv(text, "f.csv", &opts()).unwrap();
        assert_eq!(t.columns, ["ptb_z", "theo_z"], "{text:?}");
        assert_eq!(t.rows, 2);
        assert_eq!(t.column("ptb_z").unwrap(), &[0.1, 0.3]);
        assert_eq!(t.column("theo_z").unwrap(), &[0.2, 0.4]);
    }
    // a quoted field may hold the delimiter in a header name
    let t = parse_csv("\"a,b\",c\n1,2\n", "f.csv", &opts()).unwrap();
    assert_eq!(t.columns, ["a,b", "c"]);
}

#[test]
fn converts_units_to_radians() {
    let mut o = opts();
    o.units = vec![("a".into(), AngleUnit::Deg), ("b".into(), AngleUnit::Arcsec)];
    o.default_unit = Some(AngleUnit::Mrad);
    let t = parse_csv("a,b,c\n180,3600,2\n", "f.csv", &o).unwrap();
    assert_eq!(t.column("a").unwrap()[0], std::f64::consts::PI);
    assert!((t.column("b").unwrap()[0] - std::f64::consts::PI / 180.0).abs() < 1e-18);
    assert_eq!(t.column("c").unwrap()[0], 2e-3);
    assert_eq!(AngleUnit::parse("µrad", "u").unwrap().to_rad(), 1e-6);
    assert!(AngleUnit::parse("grad", "units").is_err());
}

fn csv_err(text: &str) -> (usize, usize, String) {
    match parse_csv(text, "bench.csv", &opts()) {
        Err(Error::Csv { source, line, column, message }) => {
            assert_eq!(source, "bench.csv");
            (line, column, message)
        }
        other => panic!("{text:?}: expected a CSV error, got {other:?}"),
    }
}

#[test]
fn errors_name_line_and_column() {
    let (l, c, m) = csv_err("a,b\n1,2\n3,x\n");
    assert_eq!((l, c), (3, 2), "{m}");
    assert!(m.contains("\"b\"") && m.contains("\"x\""), "{m}");
    let (l, c, _) = csv_err("a,b\n1,2\n\n3,\n");
    assert_eq!((l, c), (4, 2));
    let (l, c, m) = csv_err("a,b\n1,NaN\n");
    assert_eq!((l, c), (2, 2));
    assert!(m.contains("finite"));
    let (l, _, _) = csv_err("a,b\n1,inf\n");
    assert_eq!(l, 2);
    let (l, c, m) = csv_err("a,b\n1,2\n3,4,5\n");
    assert_eq!((l, c), (3, 0));
    assert!(m.contains("expected 2 fields"), "{m}");
    let (l, c, _) = csv_err("a,a\n1,2\n");
    assert_eq!((l, c), (1, 2));
    let (l, c, _) = csv_err("a,,b\n1,2,3\n");
    assert_eq!((l, c), (1, 2));
    let (_, _, m) = csv_err("a,b\n");
    assert!(m.contains("at least one data row"));
    let msg = parse_csv("a,b\n1,2\n3,x\n", "bench.csv", &opts()).unwrap_err().to_string();
    assert_eq!(msg, "bench.csv: line 3, column 2: column \"b\": expected a number, found \"x\"");
}

#[test]
fn unknown_unit_column_is_an_error() {
    let mut o = opts();
    o.units = vec![("zz".into(), AngleUnit::Deg)];
    assert!(matches!(parse_csv("a\n1\n", "f.csv", &o), Err(Error::InvalidField { .. })));
}
