//! Reading the report's numbers back out of its HTML (or of a browser's DOM dump) by the ids
//! and `data-` attributes the report gives them. A tiny reader for the report's own markup,
//! not a general HTML parser.
#![allow(dead_code, clippy::unwrap_used)]

/// Undoes the report's escaping.
pub fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// The inner markup of the element with `id="{id}"` (up to its first closing tag of the same
/// name; the report never nests them).
pub fn element_text(html: &str, id: &str) -> String {
    let at = html
        .find(&format!(r#"id="{id}""#))
        .unwrap_or_else(|| panic!("no element #{id}"));
    let open = html[..at].rfind('<').unwrap();
    let name: String = html[open + 1..]
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric())
        .collect();
    let start = at + html[at..].find('>').unwrap() + 1;
    let end = start + html[start..].find(&format!("</{name}>")).unwrap();
    html[start..end].to_string()
}

/// The rows of table `#{table}` keyed by their `{key}` attribute: each row's cells as
/// `(data-col, text)`, unescaped.
pub fn cells_of_rows(html: &str, table: &str, key: &str) -> Vec<(String, Vec<(String, String)>)> {
    let body = element_text(html, table);
    let mut out = Vec::new();
    let marker = format!(r#"<tr {key}=""#);
    for chunk in body.split(&marker).skip(1) {
        let id_end = chunk.find('"').unwrap();
        let id = unescape(&chunk[..id_end]);
        let row = &chunk[..chunk.find("</tr>").unwrap()];
        let mut cells = Vec::new();
        for cell in row.split("<td").skip(1) {
            let col = cell
                .split(r#"data-col=""#)
                .nth(1)
                .map(|s| unescape(&s[..s.find('"').unwrap()]))
                .unwrap_or_default();
            let text_start = cell.find('>').unwrap() + 1;
            let text_end = cell.find("</td>").unwrap();
            cells.push((col, unescape(&cell[text_start..text_end])));
        }
        out.push((id, cells));
    }
    out
}
