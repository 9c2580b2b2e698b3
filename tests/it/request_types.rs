//! The request types of `pkg/cascal.d.ts` take exactly the fields the core's request
//! parsers take: each interface's keys against the parser's key list (native only: it reads
//! the file).

/// The keys of `export interface NAME { key: …; key?: …; … }` in the d.ts, top level only.
fn interface_keys(dts: &str, name: &str) -> Vec<String> {
    let head = format!("export interface {name} {{");
    let start = dts.find(&head).unwrap_or_else(|| panic!("pkg/cascal.d.ts: no interface {name}"));
    let body = &dts[start + head.len()..];
    let (mut depth, mut key, mut keys, mut at_key) = (0i32, String::new(), Vec::new(), true);
    for c in body.chars() {
        match c {
            '{' | '(' | '[' => depth += 1,
            '}' | ')' | ']' if depth == 0 => break,
            '}' | ')' | ']' => depth -= 1,
            ';' if depth == 0 => at_key = true,
            ':' | '?' if depth == 0 && at_key => {
                keys.push(std::mem::take(&mut key).trim().to_string());
                at_key = false;
            }
            _ if depth == 0 && at_key => key.push(c),
            _ => {}
        }
    }
    keys.sort();
    keys
}

fn sorted(keys: &[&str]) -> Vec<String> {
    let mut k: Vec<String> = keys.iter().map(|s| s.to_string()).collect();
    k.sort();
    k
}

#[test]
fn the_typescript_request_types_take_exactly_the_parsers_fields() {
    let dts = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pkg/cascal.d.ts"))
        .expect("pkg/cascal.d.ts");
    let cases: [(&str, &[&str]); 4] = [
        ("FitRequest", cascal::gp::FitRequest::KEYS),
        ("CascadeRequest", cascal::cascade::REQUEST_KEYS),
        ("CascadeStage", cascal::cascade::STAGE_KEYS),
        ("CpaRequest", cascal::cpa::CpaRequest::KEYS),
    ];
    for (name, keys) in cases {
        assert_eq!(
            interface_keys(&dts, name),
            sorted(keys),
            "d.ts {name} against the core's parser"
        );
    }
}
