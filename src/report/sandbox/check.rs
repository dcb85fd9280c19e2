//! The sandbox's static checks of a templates folder, run before any computing: no
//! forbidden function, includes and imports only of the folder's own templates, no
//! recursion through includes, imports and macros, loops nested at most
//! [`MAX_LOOP_DEPTH`] deep, `range` with literal bounds within [`MAX_RANGE`].

use super::{FORBIDDEN, MAX_LOOP_DEPTH, MAX_RANGE};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use tera::ast::{Expr, ExprVal, Node};

/// Static checks of parsed templates `(name, template)`: forbidden functions, includes
/// of unknown names, loops nested too deep, `range` with literal bounds over the limit,
/// and recursion through includes, imports and macros. Returns the template at fault
/// and the message.
pub fn check(templates: &[(String, tera::Template)]) -> Result<(), (String, String)> {
    let names: BTreeSet<&str> = templates.iter().map(|(n, _)| n.as_str()).collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (name, t) in templates {
        for (file, _) in &t.imported_macro_files {
            if !names.contains(file.as_str()) {
                return Err((name.clone(), unknown(file)));
            }
        }
        if let Some(p) = &t.parent
            && !names.contains(p.as_str())
        {
            return Err((name.clone(), unknown(p)));
        }
        let mut w = Walker {
            template: t,
            names: &names,
            graph: &mut graph,
        };
        w.nodes(&t.ast, name, 0).map_err(|m| (name.clone(), m))?;
        for (m, def) in &t.macros {
            w.nodes(&def.body, &format!("{name}::{m}"), 0)
                .map_err(|msg| (name.clone(), msg))?;
        }
    }
    // A cycle in the graph is unbounded recursion.
    let mut state: BTreeMap<&str, u8> = BTreeMap::new();
    for start in graph.keys() {
        if let Some(cycle) = find_cycle(&graph, start, &mut state, &mut Vec::new()) {
            let template = cycle[0].split("::").next().unwrap_or("").to_string();
            return Err((
                template,
                format!(
                    "recursion is not allowed in templates: {}",
                    cycle.join(" -> ")
                ),
            ));
        }
    }
    Ok(())
}

fn unknown(n: &str) -> String {
    format!(
        "`{n}` is not a template of this folder or a built-in one (only those can be included, imported or extended)"
    )
}

fn find_cycle<'a>(
    g: &'a BTreeMap<String, BTreeSet<String>>,
    n: &'a str,
    state: &mut BTreeMap<&'a str, u8>,
    stack: &mut Vec<&'a str>,
) -> Option<Vec<String>> {
    match state.get(n) {
        Some(2) => return None,
        Some(1) => {
            let i = stack.iter().position(|s| *s == n).unwrap_or(0);
            let mut c: Vec<String> = stack[i..].iter().map(|s| s.to_string()).collect();
            c.push(n.to_string());
            return Some(c);
        }
        _ => {}
    }
    state.insert(n, 1);
    stack.push(n);
    if let Some(next) = g.get(n) {
        for m in next {
            if let Some(c) = find_cycle(g, m, state, stack) {
                return Some(c);
            }
        }
    }
    stack.pop();
    state.insert(n, 2);
    None
}

/// Whether `e` appends the variable `key` to something (`key ~ ...`, `key | concat`).
fn grows(e: &Expr, key: &str) -> bool {
    fn mentions(v: &ExprVal, key: &str) -> bool {
        match v {
            ExprVal::Ident(i) => i == key || i.starts_with(&format!("{key}.")),
            ExprVal::StringConcat(s) => s.values.iter().any(|v| mentions(v, key)),
            ExprVal::Math(m) => mentions(&m.lhs.val, key) || mentions(&m.rhs.val, key),
            ExprVal::Array(a) => a.iter().any(|x| mentions(&x.val, key)),
            ExprVal::FunctionCall(f) => f.args.values().any(|x| mentions(&x.val, key)),
            ExprVal::MacroCall(f) => f.args.values().any(|x| mentions(&x.val, key)),
            _ => false,
        }
    }
    let concat = e.filters.iter().any(|f| f.name == "concat");
    let joined = matches!(e.val, ExprVal::StringConcat(_));
    (concat || joined) && mentions(&e.val, key)
        || e.filters
            .iter()
            .any(|f| f.name == "concat" && f.args.values().any(|x| mentions(&x.val, key)))
}

struct Walker<'a> {
    template: &'a tera::Template,
    names: &'a BTreeSet<&'a str>,
    graph: &'a mut BTreeMap<String, BTreeSet<String>>,
}

impl Walker<'_> {
    fn edge(&mut self, from: &str, to: String) {
        self.graph.entry(from.to_string()).or_default().insert(to);
    }

    fn nodes(&mut self, nodes: &[Node], ctx: &str, depth: usize) -> Result<(), String> {
        for n in nodes {
            match n {
                Node::VariableBlock(_, e) => self.expr(e, ctx)?,
                Node::Include(_, targets, _) => {
                    for t in targets {
                        if !self.names.contains(t.as_str()) {
                            return Err(unknown(t));
                        }
                        self.edge(ctx, t.clone());
                    }
                }
                Node::Extends(_, p) => self.edge(ctx, p.clone()),
                Node::ImportMacro(..) | Node::MacroDefinition(..) => {}
                Node::Set(_, s) => {
                    if depth > 0 && grows(&s.value, &s.key) {
                        return Err(format!(
                            "`set {}` inside a loop appends `{}` to itself (`~` or `concat`), which can grow without bound",
                            s.key, s.key
                        ));
                    }
                    self.expr(&s.value, ctx)?
                }
                Node::FilterSection(_, f, _) => {
                    self.call_args(&f.filter.args, ctx)?;
                    self.nodes(&f.body, ctx, depth)?;
                }
                Node::Block(_, b, _) => self.nodes(&b.body, ctx, depth)?,
                Node::Forloop(_, f, _) => {
                    if depth + 1 > MAX_LOOP_DEPTH {
                        return Err(format!(
                            "`for` loops nested more than {MAX_LOOP_DEPTH} deep"
                        ));
                    }
                    self.expr(&f.container, ctx)?;
                    self.nodes(&f.body, ctx, depth + 1)?;
                    if let Some(b) = &f.empty_body {
                        self.nodes(b, ctx, depth)?;
                    }
                }
                Node::If(i, _) => {
                    for (_, e, body) in &i.conditions {
                        self.expr(e, ctx)?;
                        self.nodes(body, ctx, depth)?;
                    }
                    if let Some((_, body)) = &i.otherwise {
                        self.nodes(body, ctx, depth)?;
                    }
                }
                Node::Super
                | Node::Text(_)
                | Node::Raw(..)
                | Node::Break(_)
                | Node::Continue(_)
                | Node::Comment(..) => {}
            }
        }
        Ok(())
    }

    fn call_args(&mut self, args: &HashMap<String, Expr>, ctx: &str) -> Result<(), String> {
        for e in args.values() {
            self.expr(e, ctx)?;
        }
        Ok(())
    }

    fn expr(&mut self, e: &Expr, ctx: &str) -> Result<(), String> {
        for f in &e.filters {
            self.call_args(&f.args, ctx)?;
        }
        match &e.val {
            ExprVal::FunctionCall(f) => {
                if FORBIDDEN.contains(&f.name.as_str()) {
                    return Err(format!(
                        "`{}` is not available: templates cannot read the environment, the clock or the file system",
                        f.name
                    ));
                }
                if f.name == "range" {
                    let lit = |k: &str| match f.args.get(k).map(|e| &e.val) {
                        Some(ExprVal::Int(i)) => Some(*i),
                        _ => None,
                    };
                    if let Some(end) = lit("end") {
                        let start = lit("start").unwrap_or(0);
                        let step = lit("step_by").unwrap_or(1).max(1);
                        if (end as i128 - start as i128) / step as i128 > MAX_RANGE as i128 {
                            return Err(format!(
                                "range(end={end}) yields more than the {MAX_RANGE} numbers a range may"
                            ));
                        }
                    }
                }
                self.call_args(&f.args, ctx)
            }
            ExprVal::MacroCall(m) => {
                let file = if m.namespace == "self" {
                    Some(self.template.name.clone())
                } else {
                    self.template
                        .imported_macro_files
                        .iter()
                        .find(|(_, ns)| *ns == m.namespace)
                        .map(|(f, _)| f.clone())
                };
                if let Some(f) = file {
                    self.edge(ctx, format!("{f}::{}", m.name));
                }
                self.call_args(&m.args, ctx)
            }
            ExprVal::Math(m) => {
                self.expr(&m.lhs, ctx)?;
                self.expr(&m.rhs, ctx)
            }
            ExprVal::Logic(m) => {
                self.expr(&m.lhs, ctx)?;
                self.expr(&m.rhs, ctx)
            }
            ExprVal::In(m) => {
                self.expr(&m.lhs, ctx)?;
                self.expr(&m.rhs, ctx)
            }
            ExprVal::Test(t) => {
                for a in &t.args {
                    self.expr(a, ctx)?;
                }
                Ok(())
            }
            ExprVal::Array(a) => {
                for x in a {
                    self.expr(x, ctx)?;
                }
                Ok(())
            }
            ExprVal::StringConcat(s) => {
                for v in &s.values {
                    self.expr(&Expr::new(v.clone()), ctx)?;
                }
                Ok(())
            }
            ExprVal::String(_)
            | ExprVal::Int(_)
            | ExprVal::Float(_)
            | ExprVal::Bool(_)
            | ExprVal::Ident(_) => Ok(()),
        }
    }
}
