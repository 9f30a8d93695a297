// Sort (click a header; again to reverse) and filter the parts table. Self-contained: no network.
(function () {
  "use strict";
  var table = document.getElementById("parts");
  if (!table) { return; }
  var body = table.tBodies[0];
  var headers = table.tHead.rows[0].cells;
  var count = document.getElementById("shown");

  function key(row, col) {
    var cell = row.cells[col];
    var v = cell.hasAttribute("data-v") ? cell.getAttribute("data-v") : cell.textContent.trim();
    return v;
  }
  function compare(a, b) {
    if (a === b) { return 0; }
    if (a === "") { return 1; }  // empty values (failed parts) sort last either way
    if (b === "") { return -1; }
    var x = Number(a), y = Number(b);
    if (!isNaN(x) && !isNaN(y)) { return x - y; }
    return a.localeCompare(b);
  }
  function sortBy(col) {
    var th = headers[col];
    var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
    for (var i = 0; i < headers.length; i++) { headers[i].removeAttribute("aria-sort"); }
    th.setAttribute("aria-sort", dir === 1 ? "ascending" : "descending");
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (r1, r2) {
      var a = key(r1, col), b = key(r2, col);
      if (a === "" || b === "") { return compare(a, b); }
      return dir * compare(a, b);
    });
    rows.forEach(function (r) { body.appendChild(r); });
  }
  var original = Array.prototype.slice.call(body.rows);
  var sortSelect = document.getElementById("sort-by");
  sortSelect.addEventListener("change", function () {
    if (sortSelect.value === "") {  // the page's own order: flagged and failed first
      for (var i = 0; i < headers.length; i++) { headers[i].removeAttribute("aria-sort"); }
      original.forEach(function (r) { body.appendChild(r); });
    } else {
      var th = headers[Number(sortSelect.value)];
      th.removeAttribute("aria-sort");  // always ascending from the menu
      sortBy(Number(sortSelect.value));
    }
  });
  for (var i = 0; i < headers.length; i++) {
    (function (col) {
      headers[col].addEventListener("click", function () { sortBy(col); });
      headers[col].addEventListener("keydown", function (e) {
        if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sortBy(col); }
      });
    })(i);
  }

  var text = document.getElementById("filter-text");
  var status = document.getElementById("filter-status");
  var flagged = document.getElementById("filter-flagged");
  function applyFilter() {
    var q = text.value.trim().toLowerCase(), st = status.value, onlyFlagged = flagged.checked, shown = 0;
    Array.prototype.forEach.call(body.rows, function (r) {
      var ok = (!q || r.textContent.toLowerCase().indexOf(q) >= 0) &&
               (!st || r.getAttribute("data-status") === st) &&
               (!onlyFlagged || r.getAttribute("data-flagged") === "1");
      r.hidden = !ok;
      if (ok) { shown++; }
    });
    count.textContent = String(shown);
  }
  var more = document.getElementById("more-columns");
  function applyColumns() { table.classList.toggle("brief", !more.checked); }
  more.addEventListener("change", applyColumns);
  applyColumns();
  text.addEventListener("input", applyFilter);
  status.addEventListener("change", applyFilter);
  flagged.addEventListener("change", applyFilter);
  applyFilter();
})();
