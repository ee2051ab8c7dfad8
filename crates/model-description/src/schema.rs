//! Checks generated modelDescription documents against the official XSD schemas of FMI 2.0
//! and FMI 3.0 and fmpy's semantic rules, for the tests of this crate and of the FMU crates.
//!
//! The schemas are the ones fmpy ships (`fmpy/schema/fmi2`, `fmpy/schema/fmi3`, the
//! standards' own files); the check runs the test suite's Python (`CFT_PYTHON`, else the
//! repository's `.venv` that `scripts/setup.sh` creates) with lxml's `XMLSchema`, then
//! `fmpy.read_model_description(…, validate=True, validate_variable_names=True,
//! validate_model_structure=True)`, and reports every problem either finds.

use crate::package::FmiVersion;
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};

/// Why a set of documents could not be shown valid.
#[derive(Debug, thiserror::Error)]
pub enum SchemaError {
    #[error(
        "no Python to run the schema check: set CFT_PYTHON or run scripts/setup.sh (which creates {tried})"
    )]
    NoPython { tried: String },
    #[error("{what}: {message}")]
    Io { what: &'static str, message: String },
    #[error("the documents are not valid:\n{problems}")]
    Invalid { problems: String },
}

/// The Python of the test suite: `CFT_PYTHON`, else the repository's `.venv`.
pub fn test_python() -> Result<PathBuf, SchemaError> {
    if let Some(p) = std::env::var_os("CFT_PYTHON") {
        return Ok(PathBuf::from(p));
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    if venv.exists() {
        Ok(venv)
    } else {
        Err(SchemaError::NoPython { tried: "<repository>/.venv/bin/python".to_string() })
    }
}

const CHECK: &str = r#"
import os, sys
import fmpy
from lxml import etree
from fmpy.model_description import read_model_description

schemas = os.path.join(os.path.dirname(fmpy.__file__), 'schema')
problems = []
for version, path in zip(sys.argv[1::2], sys.argv[2::2]):
    xsd = os.path.join(schemas, 'fmi' + version, 'fmi%sModelDescription.xsd' % version)
    schema = etree.XMLSchema(etree.parse(xsd))
    if not schema.validate(etree.parse(path)):
        problems += ['%s: schema: %s' % (os.path.basename(path), e) for e in schema.error_log]
    try:
        read_model_description(path, validate=True, validate_variable_names=True,
                               validate_model_structure=True)
    except Exception as e:
        found = getattr(e, 'problems', None) or [str(e)]
        problems += ['%s: fmpy: %s' % (os.path.basename(path), p) for p in found]
print('\n'.join(problems))
sys.exit(1 if problems else 0)
"#;

/// Validates each `(version, document)` against its version's schema and fmpy's rules.
pub fn validate_documents(documents: &[(FmiVersion, &str)]) -> Result<(), SchemaError> {
    static RUN: AtomicU32 = AtomicU32::new(0);
    let python = test_python()?;
    let dir = std::env::temp_dir().join(format!(
        "model-description-schema-{}-{}",
        std::process::id(),
        RUN.fetch_add(1, Ordering::Relaxed)
    ));
    let io = |what| move |e: std::io::Error| SchemaError::Io { what, message: e.to_string() };
    std::fs::create_dir_all(&dir).map_err(io("creating the temporary folder"))?;
    let mut args: Vec<String> = vec!["-c".to_string(), CHECK.to_string()];
    for (i, (version, text)) in documents.iter().enumerate() {
        let v = match version {
            FmiVersion::Fmi2 => "2",
            FmiVersion::Fmi3 => "3",
        };
        let path = dir.join(format!("document{i}-fmi{v}.xml"));
        std::fs::write(&path, text).map_err(io("writing a document"))?;
        args.push(v.to_string());
        args.push(path.to_string_lossy().into_owned());
    }
    let out = Command::new(&python).args(&args).output().map_err(io("running Python"));
    let _ = std::fs::remove_dir_all(&dir);
    let out = out?;
    if out.status.success() {
        Ok(())
    } else {
        let mut problems = String::from_utf8_lossy(&out.stdout).into_owned();
        problems.push_str(&String::from_utf8_lossy(&out.stderr));
        Err(SchemaError::Invalid { problems })
    }
}
