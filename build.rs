//! Reads `modelDescription/modelDescription.xml` (the FMI interface, the one source of truth),
//! checks it, and generates into OUT_DIR:
//! - `modelDescription.xml`: the shipped text, `guid="@GUID@"` replaced by a deterministic GUID
//!   (a name-based UUID v5 of the source text, so any interface change changes the GUID);
//! - `variables.rs`: the variable table (name, value reference, type, causality, variability,
//!   initial, start, unit, bounds, description), one enum per causality whose variants the FMU
//!   code matches exhaustively, the value-reference lookup, the GUID and the log categories.
//!
//! Nothing is written outside OUT_DIR. Any inconsistency in the XML fails the build with a
//! message naming the variable.
//!
//! The pieces: the serde types of the XML (`build/description.rs`), the checks and the checked
//! variables (`build/check.rs`), and the generated Rust (`build/generate.rs`).

#[path = "build/check.rs"]
mod check;
#[path = "build/description.rs"]
mod description;
#[path = "build/generate.rs"]
mod generate;

use check::check;
use description::ModelDescription;
use generate::generate;
use std::path::{Path, PathBuf};

const SOURCE: &str = "modelDescription/modelDescription.xml";
const GUID_PLACEHOLDER: &str = "guid=\"@GUID@\"";

fn main() {
    println!("cargo:rerun-if-changed={SOURCE}");
    println!("cargo:rerun-if-changed=build.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    let text = std::fs::read_to_string(manifest.join(SOURCE))
        .unwrap_or_else(|e| fail(&format!("cannot read {SOURCE}: {e}")));
    let md: ModelDescription = quick_xml::de::from_str(&text)
        .unwrap_or_else(|e| fail(&format!("{SOURCE} does not parse: {e}")));

    let variables = check(&md, &text);
    let guid = format!(
        "{{{}}}",
        uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, text.as_bytes())
    );
    let shipped = text.replacen(GUID_PLACEHOLDER, &format!("guid=\"{guid}\""), 1);
    write(&out_dir.join("modelDescription.xml"), &shipped);
    write(
        &out_dir.join("variables.rs"),
        &generate(&md, &variables, &guid),
    );
}

fn fail(message: &str) -> ! {
    panic!("modelDescription: {message}");
}

fn write(path: &Path, text: &str) {
    // Rewrite only on change: keeps incremental builds quiet.
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text)
            .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", path.display())));
    }
}
