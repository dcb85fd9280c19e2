// Injected into a copy of report.html by tests/browser.rs, which shows that copy in an
// iframe of the width under test (headless Chromium's window is at least 500 px wide):
// records console errors and uncaught exceptions from the start, and after load posts
// the measurements to the wrapper page, which writes them where `--dump-dom` shows them.
(function () {
  var errors = [];
  var origError = console.error;
  console.error = function () {
    errors.push(Array.prototype.join.call(arguments, " "));
    return origError.apply(console, arguments);
  };
  window.addEventListener("error", function (e) {
    errors.push("uncaught: " + (e.message || (e.target && (e.target.src || e.target.href)) || "error"));
  }, true);
  window.addEventListener("unhandledrejection", function (e) {
    errors.push("unhandled rejection: " + e.reason);
  });
  function measure() {
    // The details (collapsed by default) are opened, so their figures and tables are
    // laid out and measured too.
    document.querySelectorAll("details").forEach(function (d) { d.open = true; });
    var figures = [];
    var minFont = Infinity;
    var minFontText = "";
    document.querySelectorAll("figure svg").forEach(function (svg, i) {
      var r = svg.getBoundingClientRect();
      var vb = svg.viewBox && svg.viewBox.baseVal;
      var scale = vb && vb.width > 0 ? r.width / vb.width : 1;
      figures.push({ index: i, width: r.width, height: r.height, scale: scale });
      svg.querySelectorAll("text").forEach(function (t) {
        var px = parseFloat(getComputedStyle(t).fontSize) * scale;
        if (px < minFont) {
          minFont = px;
          minFontText = t.textContent;
        }
      });
    });
    var resources = performance.getEntriesByType("resource").map(function (e) { return e.name; });
    var out = {
      innerWidth: window.innerWidth,
      clientWidth: document.documentElement.clientWidth,
      scrollWidth: document.documentElement.scrollWidth,
      figures: figures,
      minFont: minFont === Infinity ? null : minFont,
      minFontText: minFontText,
      resources: resources,
      errors: errors
    };
    window.parent.postMessage(JSON.stringify(out), "*");
  }
  if (document.readyState === "complete") {
    measure();
  } else {
    window.addEventListener("load", measure);
  }
})();
