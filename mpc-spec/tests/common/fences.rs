//! The fenced YAML blocks of a Markdown document, for the tests that load a document's examples
//! (`spec_doc.rs`: docs/spec.md; `porting_doc.rs`: docs/porting.md).

/// A fenced YAML block of a document.
pub struct Block {
    /// 1-based line of the opening fence.
    pub line: usize,
    /// The `## ` heading it is under (empty before the first).
    pub section: String,
    /// Whether the fence is ```yaml fragment (a part of a spec) rather than ```yaml.
    pub fragment: bool,
    pub text: String,
}

/// Every ```yaml and ```yaml fragment block of `doc` (read from `path`, named in the panics);
/// any other info string that starts with `y` (```yml, ```yaml-spec) panics, and so does a block
/// left open.
pub fn yaml_blocks(doc: &str, path: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut section = String::new();
    // The block being read: `None` for another language's block.
    let mut open: Option<Option<Block>> = None;
    for (i, line) in doc.lines().enumerate() {
        if let Some(block) = &mut open {
            if line.trim_end() == "```" {
                out.extend(open.take().flatten());
            } else if let Some(b) = block {
                b.text.push_str(line);
                b.text.push('\n');
            }
            continue;
        }
        if line.starts_with("## ") {
            section = line.to_string();
        }
        let Some(info) = line.strip_prefix("```") else { continue };
        let fragment = match info.trim() {
            "yaml" => false,
            "yaml fragment" => true,
            other if other.starts_with('y') => {
                panic!("{path}:{}: use ```yaml (a complete spec) or ```yaml fragment, not ```{other}", i + 1)
            }
            _ => {
                open = Some(None);
                continue;
            }
        };
        open = Some(Some(Block { line: i + 1, section: section.clone(), fragment, text: String::new() }));
    }
    assert!(open.is_none(), "{path}: a fenced block is not closed");
    out
}
