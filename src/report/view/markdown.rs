//! Text for the two report formats: Markdown-safe text (everything the suite supplies
//! reaches `report.md` escaped, so raw HTML cannot pass through), code spans and fences
//! that cannot be broken out of, GitHub's heading anchors, and the small Markdown-to-HTML
//! conversion used for descriptions in `report.html`.

use crate::report::svg;

/// Plain text for inline Markdown (headings, table cells, link texts, list items): HTML
/// special characters as entities, Markdown punctuation backslash-escaped, `|` escaped
/// (table cells), line breaks as spaces.
pub fn md_text(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '&' => o.push_str("&amp;"),
            '\\' | '`' | '*' | '[' | ']' | '|' | '#' | '!' => {
                o.push('\\');
                o.push(c);
            }
            '\n' | '\r' => o.push(' '),
            _ => o.push(c),
        }
    }
    o
}

/// A description that stays Markdown (emphasis, code, lists), with raw HTML made
/// harmless: `<` and `&` outside code spans and fenced blocks become entities, so no tag
/// or entity of the suite's reaches the page (inside code, GitHub shows text as is).
pub fn md_block(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut fence: Option<String> = None;
    for (i, line) in s.lines().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let t = line.trim_start();
        if let Some(f) = &fence {
            out.push_str(line);
            if t.starts_with(f.as_str()) {
                fence = None;
            }
            continue;
        }
        if t.starts_with("```") || t.starts_with("~~~") {
            let ch = t.chars().next().unwrap_or('`');
            fence = Some(t.chars().take_while(|&c| c == ch).collect());
            out.push_str(line);
            continue;
        }
        let mut in_code = false;
        for c in line.chars() {
            match c {
                '`' => {
                    in_code = !in_code;
                    out.push(c);
                }
                '<' if !in_code => out.push_str("&lt;"),
                '&' if !in_code => out.push_str("&amp;"),
                _ => out.push(c),
            }
        }
    }
    if fence.is_some() {
        // An unclosed fence would swallow the rest of the report.
        out.push_str("\n```");
    }
    out
}

/// A Markdown code span holding `s` literally, whatever backticks it contains.
pub fn md_code(s: &str) -> String {
    let s = s.replace(['\n', '\r'], " ");
    let longest = longest_run(&s, '`');
    let ticks = "`".repeat(longest + 1);
    let pad = if s.starts_with('`') || s.ends_with('`') || longest > 0 {
        " "
    } else {
        ""
    };
    format!("{ticks}{pad}{s}{pad}{ticks}")
}

/// A fence longer than any run of backticks in `s`.
pub fn md_fence(s: &str) -> String {
    "`".repeat((longest_run(s, '`') + 1).max(3))
}

fn longest_run(s: &str, ch: char) -> usize {
    let (mut best, mut cur) = (0, 0);
    for c in s.chars() {
        if c == ch {
            cur += 1;
            best = best.max(cur);
        } else {
            cur = 0;
        }
    }
    best
}

/// GitHub's heading anchor.
pub fn github_anchor(s: &str) -> String {
    s.chars()
        .filter_map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                Some(c.to_lowercase().next().unwrap_or(c))
            } else if c == ' ' {
                Some('-')
            } else {
                None
            }
        })
        .collect()
}

/// A minimal Markdown-to-HTML conversion for descriptions: paragraphs (blank-line
/// separated), `- ` lists, and the inline forms of [`inline_md_html`]; everything else is
/// escaped.
pub fn md_to_html(s: &str) -> String {
    let mut out = String::new();
    let mut para: Vec<&str> = Vec::new();
    let mut items: Vec<String> = Vec::new();
    fn flush_para(para: &mut Vec<&str>, out: &mut String) {
        if !para.is_empty() {
            out.push_str(&format!("<p>{}</p>\n", inline_md_html(&para.join("\n"))));
            para.clear();
        }
    }
    fn flush_list(items: &mut Vec<String>, out: &mut String) {
        if !items.is_empty() {
            out.push_str("<ul>\n");
            for i in items.iter() {
                out.push_str(&format!("<li>{}</li>\n", inline_md_html(i)));
            }
            out.push_str("</ul>\n");
            items.clear();
        }
    }
    for line in s.lines() {
        let t = line.trim();
        if t.is_empty() {
            flush_para(&mut para, &mut out);
            flush_list(&mut items, &mut out);
        } else if let Some(item) = t.strip_prefix("- ") {
            flush_para(&mut para, &mut out);
            items.push(item.trim().to_string());
        } else if let Some(last) = items.last_mut().filter(|_| line.starts_with([' ', '\t'])) {
            // An indented line continues the list item.
            last.push('\n');
            last.push_str(t);
        } else {
            flush_list(&mut items, &mut out);
            para.push(t);
        }
    }
    flush_para(&mut para, &mut out);
    flush_list(&mut items, &mut out);
    out
}

/// Inline Markdown to HTML: `` `code` ``, `**bold**`, `*emphasis*` and `_emphasis_`
/// (underscores only at word boundaries, so `snake_case` stays as it is); unmatched
/// markers stay literal and everything else is escaped.
pub fn inline_md_html(s: &str) -> String {
    let c: Vec<char> = s.chars().collect();
    let mut out = String::new();
    inline_into(&c, &mut out);
    out
}

fn inline_into(c: &[char], out: &mut String) {
    let esc = |ch: char, out: &mut String| out.push_str(&svg::esc(ch.encode_utf8(&mut [0; 4])));
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch == '`'
            && let Some(j) = (i + 1..c.len()).find(|&j| c[j] == '`')
        {
            out.push_str("<code>");
            for &x in &c[i + 1..j] {
                esc(x, out);
            }
            out.push_str("</code>");
            i = j + 1;
            continue;
        }
        if ch == '*' || ch == '_' {
            let run = c[i..].iter().take_while(|&&x| x == ch).count();
            let double = ch == '*' && run >= 2;
            let n = if double { 2 } else { 1 };
            if (ch == '*' || run == 1)
                && let Some(j) = emphasis_close(c, i, n)
            {
                let tag = if double { "strong" } else { "em" };
                out.push_str(&format!("<{tag}>"));
                inline_into(&c[i + n..j], out);
                out.push_str(&format!("</{tag}>"));
                i = j + n;
                continue;
            }
            // Not an emphasis: the markers are text.
            let n = if ch == '_' { run } else { n };
            for _ in 0..n {
                esc(ch, out);
            }
            i += n;
            continue;
        }
        esc(ch, out);
        i += 1;
    }
}

/// The index of the marker closing the emphasis opened by the `n` markers at `i`, if
/// they open one: a non-space follows the opener and precedes the closer; for `_`, no
/// letter or digit precedes the opener or follows the closer. Code spans are skipped;
/// inside `*...*`, so are `**...**` pairs.
fn emphasis_close(c: &[char], i: usize, n: usize) -> Option<usize> {
    let m = c[i];
    let alnum = |k: Option<&char>| k.is_some_and(|x| x.is_alphanumeric());
    let space = |k: Option<&char>| k.is_none_or(|x| x.is_whitespace());
    if space(c.get(i + n)) || (m == '_' && i > 0 && alnum(c.get(i - 1))) {
        return None;
    }
    let mut j = i + n;
    while j < c.len() {
        if c[j] == '`'
            && let Some(k) = (j + 1..c.len()).find(|&k| c[k] == '`')
        {
            j = k + 1;
            continue;
        }
        let run = c[j..].iter().take_while(|&&x| x == m).count();
        if run == 0 {
            j += 1;
            continue;
        }
        let closes = j > i + n && !space(c.get(j - 1)) && (m != '_' || !alnum(c.get(j + run)));
        if m == '*' && n == 1 && run >= 2 {
            // A `**...**` inside `*...*`: skip the whole pair.
            if let Some(k) = emphasis_close(c, j, 2) {
                j = k + 2;
                continue;
            }
        }
        // `_` emphasis closes with a single `_` (`__` is text).
        let fits = if m == '_' { run == 1 } else { run >= n };
        if closes && fits {
            // `***` closing `**`: the last two close it (`**a *b***`).
            return Some(if n == 2 { j + run - 2 } else { j });
        }
        j += run;
    }
    None
}
