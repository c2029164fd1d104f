// lamina's report page: the selectors of the damage maps, and a self-check
// that runs only when the page is opened with #selftest (the tests do; a
// reader never needs to).
//
// A group of maps (.maps) holds selectors (select[data-key]) and figures
// (figure[data-time], figure[data-view], ...). A figure is shown when each
// selector of its group has the value the figure carries under that key.
"use strict";

(function () {
  const errors = [];
  window.addEventListener("error", function (e) {
    errors.push(String(e.message || e.type));
  });
  window.addEventListener("unhandledrejection", function (e) {
    errors.push("unhandled rejection: " + String(e.reason));
  });
  const consoleError = console.error.bind(console);
  console.error = function () {
    errors.push(Array.prototype.map.call(arguments, String).join(" "));
    consoleError.apply(null, arguments);
  };

  function selectors(group) {
    return Array.prototype.slice.call(group.querySelectorAll("select[data-key]"));
  }

  function update(group) {
    const chosen = selectors(group).map(function (s) {
      return [s.dataset.key, s.value];
    });
    group.querySelectorAll("figure[data-time]").forEach(function (figure) {
      const shown = chosen.every(function (kv) {
        return figure.dataset[kv[0]] === kv[1];
      });
      figure.hidden = !shown;
    });
  }

  // Step a selector by one option (the arrow buttons beside it).
  function step(select, by) {
    const next = select.selectedIndex + by;
    if (next < 0 || next >= select.options.length) return;
    select.selectedIndex = next;
    select.dispatchEvent(new Event("change"));
  }

  function shownMaps() {
    return Array.prototype.filter
      .call(document.querySelectorAll(".maps figure[data-time]"), function (f) {
        return !f.hidden;
      })
      .map(function (f) {
        return f.id;
      });
  }

  // The checks of #selftest: images decoded, errors caught, and whether
  // choosing another time shows other maps. The selector is put back after.
  function selfTest() {
    const images = Array.prototype.slice.call(document.images);
    const result = {
      images: images.length,
      decoded: images.filter(function (img) {
        return img.complete && img.naturalWidth > 0;
      }).length,
      groups: document.querySelectorAll(".maps").length,
      before: shownMaps(),
      after: [],
      errors: errors,
    };
    const time = document.querySelector(".maps select[data-key=time]");
    if (time && time.options.length > 1) {
      const old = time.selectedIndex;
      time.selectedIndex = time.options.length - 1;
      time.dispatchEvent(new Event("change"));
      result.after = shownMaps();
      time.selectedIndex = old;
      time.dispatchEvent(new Event("change"));
    }
    const out = document.createElement("pre");
    out.id = "lamina-selftest";
    out.hidden = true;
    out.textContent = JSON.stringify(result);
    document.body.appendChild(out);
  }

  document.addEventListener("DOMContentLoaded", function () {
    document.querySelectorAll(".maps").forEach(function (group) {
      selectors(group).forEach(function (select) {
        select.addEventListener("change", function () {
          update(group);
        });
      });
      group.querySelectorAll("button[data-step]").forEach(function (button) {
        button.addEventListener("click", function () {
          const select = group.querySelector("select[data-key=" + button.dataset.for + "]");
          if (select) step(select, Number(button.dataset.step));
        });
      });
      update(group);
    });
  });
  // Images have decoded by the load event.
  window.addEventListener("load", function () {
    if (window.location.hash === "#selftest") selfTest();
  });
})();
