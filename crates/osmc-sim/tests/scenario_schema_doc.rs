//! docs/logs.md's scenario schema (its first TOML block) names every key a scenario table
//! accepts. The keys come from the parser itself: a key the schema does not know is refused
//! with serde's list of the keys it does know, so a field added to `ScenarioFile` or one of
//! its tables without a line in the docs fails here.

use osmc_sim::scenario::ScenarioFile;

/// The tables with a fixed set of keys. `[controller]`'s keys are the controllers' declared
/// parameters, checked against docs/controllers.md by the declarations' own test.
const TABLES: &[&str] = &[
    "",
    "robot",
    "coordinates",
    "prefilter",
    "initial",
    "schedule",
    "torque_pulse",
    "square",
    "log",
    "limits",
    "metrics",
];

/// A key no table has.
const UNKNOWN: &str = "not_a_key_of_any_table";

/// The first ```toml block of docs/logs.md, split by table header: (table, its lines).
fn schema_sections() -> Vec<(String, String)> {
    let doc = include_str!("../../../docs/logs.md");
    let block: Vec<&str> = doc
        .lines()
        .skip_while(|l| l.trim() != "```toml")
        .skip(1)
        .take_while(|l| l.trim() != "```")
        .collect();
    assert!(!block.is_empty(), "docs/logs.md: no ```toml schema block");
    let mut sections = vec![(String::new(), String::new())];
    for line in block {
        // A table header may be commented out (an optional table that does not fit the
        // example's robot).
        let head = line.trim_start().trim_start_matches('#').trim_start();
        if head.starts_with('[') && head.contains(']') {
            let name = head
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or_default()
                .to_string();
            sections.push((name, String::new()));
        }
        let last = sections.last_mut().expect("one section at least");
        last.1.push_str(line);
        last.1.push('\n');
    }
    sections
}

/// The keys the parser accepts in `table`, from its refusal of [`UNKNOWN`].
fn accepted_keys(table: &str) -> Vec<String> {
    let base = include_str!("../../../scenarios/b_interleaved_3dof_zeta07.toml");
    let text = match table {
        "" => format!("{UNKNOWN} = 1\n{base}"),
        t if base.contains(&format!("\n[{t}]\n")) => base.replacen(
            &format!("\n[{t}]\n"),
            &format!("\n[{t}]\n{UNKNOWN} = 1\n"),
            1,
        ),
        t if base.contains(&format!("\n[[{t}]]\n")) => base.replacen(
            &format!("\n[[{t}]]\n"),
            &format!("\n[[{t}]]\n{UNKNOWN} = 1\n"),
            1,
        ),
        "schedule" | "torque_pulse" => format!("{base}\n[[{table}]]\n{UNKNOWN} = 1\n"),
        t => format!("{base}\n[{t}]\n{UNKNOWN} = 1\n"),
    };
    let err = toml::from_str::<ScenarioFile>(&text)
        .expect_err("an unknown key must be refused")
        .to_string();
    let expected = err
        .split_once(&format!("unknown field `{UNKNOWN}`"))
        .map(|(_, rest)| rest)
        .unwrap_or_else(|| panic!("[{table}]: not refused as an unknown field: {err}"));
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[test]
fn the_docs_schema_names_every_key_of_every_table() {
    let sections = schema_sections();
    let mut missing = Vec::new();
    for &table in TABLES {
        let keys = accepted_keys(table);
        assert!(!keys.is_empty(), "[{table}]: no accepted keys found");
        let doc: String = sections
            .iter()
            .filter(|(name, _)| name == table)
            .map(|(_, text)| text.as_str())
            .collect();
        assert!(
            !doc.is_empty(),
            "docs/logs.md's schema has no [{table}] table"
        );
        for key in keys {
            // A top-level key that is a table is named by its header.
            if table.is_empty() && sections.iter().any(|(name, _)| *name == key) {
                continue;
            }
            let said = doc.lines().any(|l| {
                l.trim_start_matches(|c: char| c == '#' || c.is_whitespace())
                    .split(';')
                    .any(|part| part.trim_start().starts_with(&format!("{key} =")))
            });
            if !said {
                missing.push(format!("[{table}] {key}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "keys the scenario parser accepts that docs/logs.md's schema does not name: {missing:?}"
    );
}

/// The file names a table cell names, with `{a,b}` expanded (`b_x_{03,07}.toml`).
fn expand(cell: &str) -> Vec<String> {
    let Some((head, rest)) = cell.split_once('{') else {
        return vec![cell.to_string()];
    };
    let (alts, tail) = rest.split_once('}').unwrap_or((rest, ""));
    alts.split(',')
        .flat_map(|a| expand(&format!("{head}{a}{tail}")))
        .collect()
}

#[test]
fn the_docs_table_of_shipped_scenarios_lists_every_file() {
    let doc = include_str!("../../../docs/logs.md");
    let listed: Vec<String> = doc
        .lines()
        .skip_while(|l| !l.starts_with("## Shipped scenarios"))
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| l.split('|').nth(1))
        .flat_map(|cell| {
            cell.split('`')
                .skip(1)
                .step_by(2)
                .flat_map(expand)
                .collect::<Vec<_>>()
        })
        .collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut shipped: Vec<String> = std::fs::read_dir(&dir)
        .expect("scenarios/")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    shipped.sort();
    let unlisted: Vec<&String> = shipped.iter().filter(|f| !listed.contains(f)).collect();
    let gone: Vec<&String> = listed.iter().filter(|f| !shipped.contains(f)).collect();
    assert!(
        unlisted.is_empty() && gone.is_empty(),
        "docs/logs.md's table of shipped scenarios: not listed {unlisted:?}, listed but not shipped {gone:?}"
    );
}
