// stratbench results site: sort a table by clicking a header, filter it with its select boxes.
// Plain browser JavaScript, no library, nothing fetched: the site works from file://.
"use strict";

(function () {
  // The exact value of a row's cell (the CSV's, kept in data-value), else its text.
  function cellValue(row, index) {
    var cell = row.cells[index];
    if (!cell) return "";
    var value = cell.getAttribute("data-value");
    return value === null ? cell.textContent.trim() : value;
  }

  // Numbers first in numeric order, then text in alphabetical order, then empty cells.
  function sortKey(value) {
    if (value === "") return [2, 0, ""];
    var number = Number(value);
    if (!isNaN(number)) return [0, number, ""];
    return [1, 0, value];
  }

  function compare(a, b) {
    var x = sortKey(a), y = sortKey(b);
    if (x[0] !== y[0]) return x[0] - y[0];
    if (x[0] === 0) return x[1] < y[1] ? -1 : (x[1] > y[1] ? 1 : 0);
    return x[2].localeCompare(y[2]);
  }

  function columnIndex(table, key) {
    var headers = table.tHead.rows[0].cells;
    for (var i = 0; i < headers.length; i++) {
      if (headers[i].getAttribute("data-key") === key) return i;
    }
    return -1;
  }

  function sortTable(table, index) {
    var header = table.tHead.rows[0].cells[index];
    var ascending = header.getAttribute("aria-sort") !== "ascending";
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    var keyed = rows.map(function (row, position) {
      return {row: row, value: cellValue(row, index), position: position};
    });
    keyed.sort(function (a, b) {
      var order = compare(a.value, b.value);
      return (ascending ? order : -order) || a.position - b.position;
    });
    keyed.forEach(function (item) { body.appendChild(item.row); });
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (cell) {
      cell.removeAttribute("aria-sort");
    });
    header.setAttribute("aria-sort", ascending ? "ascending" : "descending");
  }

  function applyFilters(table) {
    var selects = document.querySelectorAll('select[data-table="' + table.id + '"]');
    var wanted = [];
    Array.prototype.forEach.call(selects, function (select) {
      if (select.value !== "") {
        wanted.push([columnIndex(table, select.getAttribute("data-column")), select.value]);
      }
    });
    var rows = table.tBodies[0].rows, shown = 0;
    Array.prototype.forEach.call(rows, function (row) {
      var keep = wanted.every(function (w) { return cellValue(row, w[0]) === w[1]; });
      row.hidden = !keep;
      if (keep) shown += 1;
    });
    var count = document.querySelector('output[data-count-for="' + table.id + '"]');
    if (count) count.textContent = shown + " of " + rows.length + " rows";
  }

  document.addEventListener("DOMContentLoaded", function () {
    Array.prototype.forEach.call(document.querySelectorAll("table.sortable"), function (table) {
      Array.prototype.forEach.call(table.tHead.rows[0].cells, function (header, index) {
        var button = header.querySelector("button.sort");
        if (button) button.addEventListener("click", function () { sortTable(table, index); });
      });
    });
    Array.prototype.forEach.call(document.querySelectorAll("select[data-table]"), function (select) {
      var table = document.getElementById(select.getAttribute("data-table"));
      if (table) select.addEventListener("change", function () { applyFilters(table); });
    });
  });
})();
