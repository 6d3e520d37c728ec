// Typeset the math pymdownx.arithmatex leaves in the page (generic mode: \( … \) and \[ … \] inside
// .arithmatex elements) with KaTeX, which the site serves itself (assets/katex/, see scripts/mkdocs_hooks.py).
document$.subscribe(function () {
  document.querySelectorAll(".arithmatex").forEach(function (el) {
    renderMathInElement(el, {
      delimiters: [
        { left: "\\(", right: "\\)", display: false },
        { left: "\\[", right: "\\]", display: true }
      ],
      throwOnError: false
    });
  });
});
