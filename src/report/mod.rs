//! Reports: Tera templates rendering results to Markdown and HTML, with SVG figures.
