//! Where a path such as `agents[2].tuning.sway` stands in a scenario's RON text, so that a
//! validation error can give the line and column.
//!
//! A small scan, not a parser: it skips strings, characters and comments, keeps a stack of
//! the open brackets, and names each `key:` inside parentheses and each element of a list
//! by the path of the brackets around it. The text has parsed already, so it is well formed.

/// The line and column (from 1, in characters) of `path` in `text`: of the key for a field,
/// of the element's first character for a list element. A path the text does not spell out
/// (a field left to its default) falls back on the nearest enclosing item that it does.
pub(crate) fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    let mut want = path;
    loop {
        if want.is_empty() {
            return None;
        }
        if let Some(at) = find(text, want) {
            return Some(at);
        }
        want = &want[..want.rfind(['.', '['])?];
    }
}

enum Open {
    Paren { key: Option<String> },
    List { index: usize, started: bool },
    Brace,
}

fn path_of(stack: &[Open]) -> String {
    let mut path = String::new();
    for frame in stack {
        match frame {
            Open::Paren { key: Some(key) } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
            }
            Open::List {
                index,
                started: true,
            } => {
                path.push('[');
                path.push_str(&index.to_string());
                path.push(']');
            }
            _ => {}
        }
    }
    path
}

fn find(text: &str, want: &str) -> Option<(usize, usize)> {
    let chars: Vec<char> = text.chars().collect();
    // The line and column of each character.
    let mut place = Vec::with_capacity(chars.len());
    let (mut line, mut column) = (1, 1);
    for &c in &chars {
        place.push((line, column));
        if c == '\n' {
            line += 1;
            column = 1;
        } else {
            column += 1;
        }
    }
    let mut stack: Vec<Open> = Vec::new();
    let mut i = 0;
    // Skips whitespace and comments from `i`.
    let skip = |mut i: usize| {
        loop {
            if i < chars.len() && chars[i].is_whitespace() {
                i += 1;
            } else if chars.get(i) == Some(&'/') && chars.get(i + 1) == Some(&'/') {
                while i < chars.len() && chars[i] != '\n' {
                    i += 1;
                }
            } else if chars.get(i) == Some(&'/') && chars.get(i + 1) == Some(&'*') {
                i += 2;
                while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                    i += 1;
                }
                i += 2;
            } else {
                return i;
            }
        }
    };
    while i < chars.len() {
        i = skip(i);
        let Some(&c) = chars.get(i) else { break };
        if let Some(Open::List { started, .. }) = stack.last_mut()
            && !*started
            && c != ']'
        {
            *started = true;
            if path_of(&stack) == want {
                return Some(place[i]);
            }
        }
        match c {
            '(' => stack.push(Open::Paren { key: None }),
            '[' => stack.push(Open::List {
                index: 0,
                started: false,
            }),
            '{' => stack.push(Open::Brace),
            ')' | ']' | '}' => {
                stack.pop();
            }
            ',' => match stack.last_mut() {
                Some(Open::List { index, started }) => {
                    *index += 1;
                    *started = false;
                }
                Some(Open::Paren { key }) => *key = None,
                _ => {}
            },
            '"' | '\'' => {
                // A string or character: to its closing quote, past escapes.
                i += 1;
                while i < chars.len() && chars[i] != c {
                    i += if chars[i] == '\\' { 2 } else { 1 };
                }
            }
            c if c.is_alphabetic() || c == '_' => {
                let start = i;
                while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                let after = skip(i);
                if chars.get(after) == Some(&':')
                    && let Some(Open::Paren { key }) = stack.last_mut()
                {
                    *key = Some(chars[start..i].iter().collect());
                    if path_of(&stack) == want {
                        return Some(place[start]);
                    }
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::locate;

    const TEXT: &str = r#"// A wall.
(
    version: 1,
    holds: [(pos: (0, -8)), /* the top */ (pos: (0, 8), kind: Finish)],
    agents: [
        (name: "a, (b", body: Cartwheel(links: [5, 5]), start: (0, -8)),
        (name: "c", tuning: (sway: 2), start: (0, -8)),
    ],
)"#;

    #[test]
    fn fields_and_elements_are_found_where_the_text_puts_them() {
        assert_eq!(locate(TEXT, "version"), Some((3, 5)));
        assert_eq!(locate(TEXT, "holds[1]"), Some((4, 43)));
        assert_eq!(locate(TEXT, "holds[1].kind"), Some((4, 57)));
        assert_eq!(locate(TEXT, "agents[0].start"), Some((6, 57)));
        assert_eq!(locate(TEXT, "agents[0].body.links"), Some((6, 41)));
        assert_eq!(locate(TEXT, "agents[1].tuning.sway"), Some((7, 30)));
    }

    #[test]
    fn a_field_the_text_leaves_out_falls_back_on_its_item() {
        assert_eq!(locate(TEXT, "agents[1].energy"), Some((7, 9)));
        assert_eq!(locate(TEXT, "agents[1].tuning.recovery"), Some((7, 21)));
        assert_eq!(locate(TEXT, "wind.strength"), None);
        assert_eq!(locate(TEXT, ""), None);
    }
}
