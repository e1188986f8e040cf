// Layout probe of the report tests (tests/test_report_chromium.py): collapsed matrix
// columns, equations wider than their column, numbers broken across lines in table cells.
(function () {
  const out = {collapsed: [], overflow: [], broken: [], page_overflow: 0};
  const gapMin = 4;
  function contentRect(el) {
    const r = document.createRange(); r.selectNodeContents(el);
    const b = r.getBoundingClientRect(); return b;
  }
  document.querySelectorAll("mtable:not(.align)").forEach(function (t, ti) {
    t.querySelectorAll(":scope > mtr").forEach(function (row) {
      const cells = Array.from(row.querySelectorAll(":scope > mtd"));
      for (let i = 0; i + 1 < cells.length; i++) {
        const a = contentRect(cells[i]), b = contentRect(cells[i + 1]);
        if (a.width > 0 && b.width > 0 && b.left - a.right < gapMin) {
          const eq = t.closest("[id]");
          out.collapsed.push({where: eq ? eq.id : "?", gap: b.left - a.right});
          return;
        }
      }
    });
  });
  document.querySelectorAll(".equation .body").forEach(function (b) {
    if (b.scrollWidth > b.clientWidth + 1) {
      const eq = b.closest(".equation");
      out.overflow.push({where: eq && eq.id ? eq.id : "?", scroll: b.scrollWidth, client: b.clientWidth});
    }
  });
  const num = /[-+]?\d[\d.]*(?:e[-+]?\d+)?/g;
  document.querySelectorAll("td").forEach(function (td) {
    const walker = document.createTreeWalker(td, NodeFilter.SHOW_TEXT);
    let node;
    while ((node = walker.nextNode())) {
      if (node.parentElement.closest("math")) continue;
      let m; num.lastIndex = 0;
      while ((m = num.exec(node.data)) !== null) {
        if (m[0].length < 2) continue;
        const r = document.createRange();
        r.setStart(node, m.index); r.setEnd(node, m.index + m[0].length);
        const tops = new Set(Array.from(r.getClientRects()).map(function (x) { return Math.round(x.top); }));
        if (tops.size > 1) out.broken.push({text: m[0], cell: td.textContent.slice(0, 60)});
      }
    }
  });
  out.page_overflow = document.documentElement.scrollWidth - window.innerWidth;
  const pre = document.createElement("pre"); pre.id = "vimcert-measure";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
