// Typeset the page's math (pymdownx.arithmatex, generic mode: \( \) inline, \[ \] display)
// with the KaTeX vendored under assets/katex, on every page load, instant navigation too.
document$.subscribe(({ body }) => {
  renderMathInElement(body, {
    delimiters: [
      { left: "\\[", right: "\\]", display: true },
      { left: "\\(", right: "\\)", display: false },
    ],
    throwOnError: false,
  });
});
