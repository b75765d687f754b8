//! The shipped cases (`cases/*.json` at the workspace root), embedded at build time so the web
//! app's submit form offers them with no files beside the binary. A test keeps this list equal
//! to the directory.

/// One embedded case: its file stem (`cavity` for `cases/cavity.json`) and its JSON text.
pub struct Case {
    /// File stem of the case.
    pub name: &'static str,
    /// JSON text of the case.
    pub json: &'static str,
}

macro_rules! cases {
    ($($name:literal),* $(,)?) => {
        /// Every file of `cases/`.
        pub const CASES: &[Case] = &[
            $(Case { name: $name, json: include_str!(concat!("../../../cases/", $name, ".json")) },)*
        ];
    };
}

cases!(
    "cavity",
    "cavity-re100",
    "cavity-re100-fast",
    "cavity-re1000",
    "cavity-re400",
    "channel-ramp",
    "channel-re100",
    "channel-re200",
    "couette-open-re100",
    "couette-open-re1000",
    "couette-re100",
    "couette-re1000",
    "cylinder-dfg-2d1",
    "cylinder-dfg-2d2",
    "poiseuille-open-re1250",
    "poiseuille-open-re12_5",
    "poiseuille-re1250",
    "poiseuille-re12_5",
    "step-re100",
    "step-re389",
    "taylor-green-re100",
);

/// The case called `name` (file stem).
pub fn get(name: &str) -> Option<&'static Case> {
    CASES.iter().find(|c| c.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_of_cases_is_embedded_and_parses_as_a_scene() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases");
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| {
                let p = e.unwrap().path();
                (p.extension()? == "json").then(|| p.file_stem()?.to_str().map(str::to_string))?
            })
            .collect();
        on_disk.sort();
        let mut embedded: Vec<String> = CASES.iter().map(|c| c.name.to_string()).collect();
        embedded.sort();
        assert_eq!(embedded, on_disk);
        for c in CASES {
            let v: serde_json::Value = serde_json::from_str(c.json).unwrap();
            assert!(
                mlemp_core::Scene::from_value(&v).is_ok(),
                "{} is not a valid scene",
                c.name
            );
        }
    }
}
