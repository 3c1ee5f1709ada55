// The comparison page: show only the failed episodes when asked.
"use strict";

(function () {
  const box = document.getElementById("failed-only");
  const table = document.getElementById("eval-rows");
  if (!box || !table) return;
  box.addEventListener("change", () => {
    for (const tr of table.tBodies[0].rows) tr.hidden = box.checked && !tr.classList.contains("failed");
  });
})();
