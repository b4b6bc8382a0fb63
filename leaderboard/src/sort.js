(function () {
  'use strict';
  // Click (or Enter on) a column heading of the ranking to sort by it; again to reverse.
  // Ranked and unranked entries are sorted separately, so the ranked ones stay on top.
  var table = document.getElementById('ranking');
  if (!table || !table.tHead) { return; }
  var heads = table.tHead.rows[0].cells;
  function key(row, i, numeric) {
    var cell = row.cells[i];
    var v = cell ? cell.getAttribute('data-v') : null;
    if (numeric) { return v === null || v === '' ? null : parseFloat(v); }
    return (v !== null ? v : (cell ? cell.textContent : '')).toLowerCase();
  }
  function sortBy(i) {
    var th = heads[i];
    var numeric = th.getAttribute('data-sort') === 'num';
    var dir = th.getAttribute('aria-sort') === 'ascending' ? -1 : 1;
    for (var j = 0; j < heads.length; j++) {
      if (heads[j].hasAttribute('data-sort')) { heads[j].setAttribute('aria-sort', 'none'); }
    }
    th.setAttribute('aria-sort', dir > 0 ? 'ascending' : 'descending');
    Array.prototype.forEach.call(table.querySelectorAll('tbody.rows'), function (body) {
      var rows = Array.prototype.slice.call(body.rows);
      rows.sort(function (a, b) {
        var x = key(a, i, numeric), y = key(b, i, numeric);
        if (x === null || y === null) {
          if (x !== y) { return x === null ? 1 : -1; }
        } else if (x < y) {
          return -dir;
        } else if (x > y) {
          return dir;
        }
        return a.getAttribute('data-order') - b.getAttribute('data-order');
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  }
  Array.prototype.forEach.call(heads, function (th, i) {
    if (!th.hasAttribute('data-sort')) { return; }
    th.tabIndex = 0;
    th.addEventListener('click', function () { sortBy(i); });
    th.addEventListener('keydown', function (e) {
      if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); sortBy(i); }
    });
  });
})();
